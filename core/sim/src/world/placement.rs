//! Placing a written robot state so that it rests on the scene instead of inside it.
//!
//! Reference states (stable sitting poses, motion-clip frames) were recorded with other collision
//! shapes than ours, so a state written as stored can start a few centimetres inside the seat,
//! the bed or the ground; the contact solver then pushes the robot out with a kick. Lifting the
//! robot straight up by what its resting contacts need before the first step removes the kick and
//! leaves every joint angle as stored.

use super::World;
use super::state::RobotStateWrite;
use crate::error::{Result, SimError};
use physhsi_math::Vec3;
use rapier3d::prelude::*;

/// A contact counts as resting (and is resolved by lifting) when its normal is within 60° of up.
const MIN_RESTING_NORMAL_Z: f32 = 0.5;

/// Penetration (m) left alone by [`World::lift_out_of_scene`]: resting contacts settle at about
/// this depth under rapier's soft contacts anyway.
pub const LIFT_TOLERANCE_M: f32 = 0.002;

impl World {
    /// The vertical lift (m, ≥ 0) that takes every robot collider out of the ground and the
    /// enabled scene objects it rests on, at the current state: over every penetrating contact
    /// whose normal points up (within 60°), depth / normal_z. Contacts from the side or from below
    /// (a shin under a seat) cannot be resolved by lifting and are left to the solver. No step is
    /// needed: the shapes are queried directly.
    pub fn resting_penetration(&self) -> f32 {
        let world_pose = |h: ColliderHandle| self.collider_pose(h);
        let scene: Vec<ColliderHandle> = std::iter::once(self.ground)
            .chain(self.objects.iter().map(|o| o.collider))
            .filter(|h| self.physics.colliders[*h].is_enabled())
            .collect();
        let mut lift = 0.0f32;
        for (h, _) in &self.robot.colliders {
            let (pose, shape) = (world_pose(*h), self.physics.colliders[*h].shape());
            // Rough ground (a height field, which parry's pairwise contact query does not
            // take): lift the collider's box above the highest sample under it.
            let aabb = shape.compute_aabb(&pose);
            if let Some(top) = self.terrain_top_over([aabb.mins.x, aabb.maxs.x], [aabb.mins.y, aabb.maxs.y]) {
                lift = lift.max(top - aabb.mins.z);
            }
            for s in &scene {
                // Scene shape first: parry 0.31 returns wrong contacts for (convex, half-space).
                let contact = rapier3d::parry::query::contact(
                    &world_pose(*s),
                    self.physics.colliders[*s].shape(),
                    &pose,
                    shape,
                    0.0,
                );
                if let Ok(Some(c)) = contact
                    && c.dist < 0.0
                    && c.normal1.z >= MIN_RESTING_NORMAL_Z
                {
                    lift = lift.max(-c.dist / c.normal1.z);
                }
            }
        }
        lift
    }

    /// How deep (m, ≥ 0) the robot's colliders reach into scene object `id` at the current
    /// state, in any direction (e.g. a box written into the hands of a carrying pose), queried
    /// directly, no step needed.
    pub fn object_penetration(&self, id: super::ObjectId) -> Result<f32> {
        let object = self.object(id)?.collider;
        let (object_pose, object_shape) =
            (self.collider_pose(object), self.physics.colliders[object].shape());
        let mut depth = 0.0f32;
        for (h, _) in &self.robot.colliders {
            let contact = rapier3d::parry::query::contact(
                &object_pose,
                object_shape,
                &self.collider_pose(*h),
                self.physics.colliders[*h].shape(),
                0.0,
            );
            if let Ok(Some(c)) = contact {
                depth = depth.max(-c.dist);
            }
        }
        Ok(depth)
    }

    /// A collider's world pose from its parent body's current pose (colliders' own poses are
    /// refreshed only by a step).
    fn collider_pose(&self, h: ColliderHandle) -> Pose {
        let c = &self.physics.colliders[h];
        match (c.parent(), c.position_wrt_parent()) {
            (Some(parent), Some(local)) => *self.physics.bodies[parent].position() * *local,
            _ => *c.position(),
        }
    }

    /// Lifts the robot straight up until no resting contact ([`World::resting_penetration`]) is
    /// more than [`LIFT_TOLERANCE_M`] deep, keeping joints and velocities; returns the total lift (m). One
    /// pass is exact for horizontal surfaces (seats, beds, the ground); tilted contacts may take a
    /// few. Fails, with the state restored, if more than `max_lift` would be needed.
    pub fn lift_out_of_scene(&mut self, max_lift: f32) -> Result<f32> {
        let before = self.robot();
        let write_lifted = |world: &mut World, dz: f32| {
            world.write_robot_state(&RobotStateWrite {
                root_pos: before.root_pos + Vec3::new(0.0, 0.0, dz),
                root_rot: before.root_rot,
                lin_vel: before.lin_vel_world,
                ang_vel: before.ang_vel_world,
                q: before.q,
                qd: before.qd,
            })
        };
        let mut lift = 0.0f32;
        for _ in 0..8 {
            let depth = self.resting_penetration();
            if depth <= LIFT_TOLERANCE_M {
                return Ok(lift);
            }
            lift += depth;
            if lift > max_lift {
                break;
            }
            write_lifted(self, lift)?;
        }
        write_lifted(self, 0.0)?;
        Err(SimError::input(
            "robot placement",
            format!("the robot is still inside the scene after a {lift:.3} m lift (limit {max_lift} m)"),
        ))
    }
}
