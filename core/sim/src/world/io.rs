//! Reading and writing the robot's state, named link poses, contact forces and the collision
//! snapshot used by recordings and the collision-model picture.

use super::World;
use super::state::{RobotState, RobotStateWrite};
use crate::convert::{pose_na, pose_rp, quat_na, vec_na, vec_rp};
use crate::error::{Result, SimError};
use crate::model::{Body, Link, NUM_JOINTS};
use physhsi_math::{Quat, Vec3};

/// Geometry of one collision shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeKind {
    /// A box with these half extents (m).
    Box {
        /// Half extents along the shape's local axes.
        half_extents: Vec3,
    },
    /// The infinite ground plane (normal +z) at the instance's height.
    Plane,
    /// Rough ground: a square height map, drawn as the slab its relief spans.
    Terrain {
        /// Half the map's edge length (m).
        half_size: f32,
        /// Height of the relief, highest minus lowest sample (m).
        relief: f32,
    },
}

/// One collision shape in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeInstance {
    /// `robot/<urdf link>`, `ground`, or the object's name.
    pub name: String,
    /// Primitive and size.
    pub kind: ShapeKind,
    /// Centre position (world).
    pub pos: Vec3,
    /// Orientation (world).
    pub rot: Quat,
    /// `false` for hidden objects.
    pub enabled: bool,
}

impl World {
    /// The robot's state.
    pub fn robot(&self) -> RobotState {
        let rb = &self.physics.bodies[self.robot.bodies[0]];
        let (root_pos, root_rot) = pose_na(rb.position());
        let lin_vel_world = vec_na(rb.velocity_at_point(rb.position().translation));
        let ang_vel_world = vec_na(rb.angvel());
        let inv = root_rot.inverse();
        let (q, qd) = self.joint_state();
        RobotState {
            root_pos,
            root_rot,
            lin_vel_world,
            ang_vel_world,
            lin_vel_base: inv * lin_vel_world,
            ang_vel_base: inv * ang_vel_world,
            projected_gravity: inv * Vec3::new(0.0, 0.0, -1.0),
            q,
            qd,
            tau: self.tau,
            tau_raw: self.tau_raw,
            max_abs_tau: self.max_abs_tau,
        }
    }

    /// Writes a full robot state and refreshes forward kinematics (every link pose follows the
    /// new root and joints before the next step). Joint positions are clipped to the URDF limits.
    /// Call [`World::reset_delay_buffer`] afterwards at an episode reset.
    pub fn write_robot_state(&mut self, s: &RobotStateWrite) -> Result<()> {
        let fields: [(&'static str, &[f32]); 6] = [
            ("RobotStateWrite.root_pos", s.root_pos.as_slice()),
            ("RobotStateWrite.root_rot", s.root_rot.coords.as_slice()),
            ("RobotStateWrite.lin_vel", s.lin_vel.as_slice()),
            ("RobotStateWrite.ang_vel", s.ang_vel.as_slice()),
            ("RobotStateWrite.q", &s.q),
            ("RobotStateWrite.qd", &s.qd),
        ];
        for (what, v) in fields {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(SimError::input(what, format!("component {i} is {}", v[i])));
            }
        }
        let (q_now, _) = self.joint_state();
        if !q_now.iter().all(|v| v.is_finite()) {
            return Err(SimError::input(
                "World state",
                "the current joint state is non-finite; call reset_to_default()",
            ));
        }
        let (lower, upper) = (self.model.lower_limits(), self.model.upper_limits());
        let root_handle = self.robot.bodies[0];
        let pose = pose_rp(&s.root_pos, &s.root_rot);
        self.physics.bodies[root_handle].set_position(pose, true);
        let mb = &mut self.physics.multibody_joints.get_multibody_mut(self.robot.multibody);
        let Some(mb) = mb.as_deref_mut() else {
            return Err(SimError::input("World state", "the robot multibody is missing"));
        };
        let mut disp = vec![0.0; mb.ndofs()];
        for j in 0..NUM_JOINTS {
            disp[self.robot.dofs[j]] = s.q[j].clamp(lower[j], upper[j]) - q_now[j];
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&self.physics.bodies, true);
        mb.update_rigid_bodies(&mut self.physics.bodies, true);
        // Generalized root velocity is the pelvis centre-of-mass velocity in world axes.
        let rb = &self.physics.bodies[root_handle];
        let com = vec_na(rb.center_of_mass());
        let v_com = s.lin_vel + s.ang_vel.cross(&(com - s.root_pos));
        let mut vel = mb.generalized_velocity_mut();
        if !self.robot.root_fixed {
            for k in 0..3 {
                vel[k] = v_com[k];
                vel[3 + k] = s.ang_vel[k];
            }
        }
        for j in 0..NUM_JOINTS {
            vel[self.robot.dofs[j]] = s.qd[j];
        }
        let rb = &mut self.physics.bodies[root_handle];
        rb.set_linvel(vec_rp(&v_com), true);
        rb.set_angvel(vec_rp(&s.ang_vel), true);
        Ok(())
    }

    /// World pose of a named link.
    pub fn link_pose(&self, link: Link) -> (Vec3, Quat) {
        let (body, local) = self.model.link_frames[link as usize];
        let rb = &self.physics.bodies[self.robot.bodies[body]];
        pose_na(&(*rb.position() * local))
    }

    /// Sum of the contact normal force magnitudes (N) on a body's colliders during the last
    /// substep.
    pub fn contact_force(&self, body: Body) -> f32 {
        let dt = self.cfg.dt;
        self.robot
            .colliders
            .iter()
            .filter(|(_, b)| *b == body)
            .flat_map(|(h, _)| self.physics.narrow_phase.contact_pairs_with(*h))
            .map(|pair| pair.total_impulse_magnitude() / dt)
            .sum()
    }

    /// Pairs of robot bodies currently in contact with each other (self-collision).
    pub fn self_contacts(&self) -> Vec<(Body, Body)> {
        let part = |h| self.robot.colliders.iter().find(|(c, _)| *c == h).map(|(_, b)| *b);
        let mut out = Vec::new();
        for (h, body) in &self.robot.colliders {
            for pair in self.physics.narrow_phase.contact_pairs_with(*h) {
                if !pair.has_any_active_contact() || pair.collider1 != *h {
                    continue;
                }
                if let Some(other) = part(pair.collider2) {
                    out.push((*body, other));
                }
            }
        }
        out
    }

    /// Every collision shape (robot boxes, ground, scene objects) in the world frame.
    pub fn collision_shapes(&self) -> Vec<ShapeInstance> {
        let mut out = Vec::with_capacity(self.robot.colliders.len() + 1 + self.objects.len());
        for ((h, _), spec) in self.robot.colliders.iter().zip(self.model.colliders()) {
            let c = &self.physics.colliders[*h];
            let (pos, rot) = pose_na(c.position());
            out.push(ShapeInstance {
                name: format!("robot/{}", spec.part.urdf_link()),
                kind: ShapeKind::Box { half_extents: vec_na(spec.half_extents) },
                pos,
                rot,
                enabled: true,
            });
        }
        out.push(ShapeInstance {
            name: "ground".to_string(),
            kind: ShapeKind::Plane,
            pos: Vec3::new(0.0, 0.0, self.plane_height()),
            rot: Quat::identity(),
            enabled: true,
        });
        if let Some(map) = self.terrain() {
            let (lo, hi) = map.range();
            out.push(ShapeInstance {
                name: "terrain".to_string(),
                kind: ShapeKind::Terrain { half_size: map.size_m() / 2.0, relief: hi - lo },
                pos: Vec3::new(0.0, 0.0, (lo + hi) / 2.0),
                rot: Quat::identity(),
                enabled: true,
            });
        }
        for (_, o) in self.objects_iter() {
            let c = &self.physics.colliders[o.collider];
            out.push(ShapeInstance {
                name: o.spec.name.clone(),
                kind: ShapeKind::Box { half_extents: o.spec.half_extents },
                pos: vec_na(c.position().translation),
                rot: quat_na(c.position().rotation),
                enabled: c.is_enabled(),
            });
        }
        out
    }
}
