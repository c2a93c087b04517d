//! The Unitree G1 (29 DoF) read once from the shared URDF and shared by every world via `Arc`.
//!
//! Joint order is `config/joint_id.txt` order, checked against the URDF's depth-first revolute
//! joint order (a mismatch is an error). Gains come from the release's substring table
//! (spec §1.2), effort and position limits from the URDF, default poses from spec §1.2.

mod collision;
mod gains;
mod links;
mod tree;

pub use collision::{CollisionGroup, RobotCollider};
pub use links::{Body, Link};

pub(crate) use tree::Tree;

use crate::convert::{pose_na, vec_na};
use crate::error::{Result, SimError};
use physhsi_math::{Quat, Vec3};
use rapier3d::math::Pose;
use rapier3d::prelude::{MassProperties, MeshConverter};
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};
use std::path::Path;
use std::sync::Arc;

pub use physhsi_assets::joints::NUM_JOINTS;

/// A per-joint array in `joint_id.txt` order.
pub type JointArray = [f32; NUM_JOINTS];

/// Options for building the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ModelOptions {
    /// Limited self-collision (leg vs leg, hands vs trunk and the other hand); `false` = the robot
    /// collides with the scene only (faster).
    pub self_collision: bool,
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self { self_collision: true }
    }
}

/// Which default pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DefaultPose {
    /// The standing pose of carrybox, sitdown, liedown and styleloco.
    Standing,
    /// The seated pose of the standup task.
    Seated,
}

/// One actuated joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// URDF joint name.
    pub name: String,
    /// Proportional gain (N·m/rad).
    pub kp: f32,
    /// Derivative gain (N·m·s/rad).
    pub kd: f32,
    /// URDF effort limit (N·m): |τ| never exceeds it.
    pub effort: f32,
    /// Lower position limit (rad).
    pub lower: f32,
    /// Upper position limit (rad).
    pub upper: f32,
    /// URDF velocity limit (rad/s), informative.
    pub velocity_limit: f32,
}

/// The G1 model: kinematic tree, gains, limits, frames and collision boxes.
#[derive(Debug)]
pub struct G1Model {
    pub(crate) tree: Tree,
    joints: Vec<JointSpec>,
    standing: JointArray,
    seated: JointArray,
    colliders: Vec<RobotCollider>,
    /// (body, pose in body) of every [`Link`], indexed by `Link as usize`.
    pub(crate) link_frames: Vec<(usize, Pose)>,
    pub(crate) options: ModelOptions,
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| SimError::Io { path: path.to_path_buf(), source })
}

impl G1Model {
    /// Loads `assets/g1/urdf/g1_29dof.urdf` and `config/joint_id.txt` from the shared data.
    pub fn load(assets: &physhsi_assets::Assets, options: &ModelOptions) -> Result<Arc<G1Model>> {
        let urdf_path = assets.require(assets.g1_urdf(), "the G1 URDF")?;
        let order_path = assets.require(assets.joint_id_file(), "the joint order file")?;
        Self::from_files(&urdf_path, &order_path, options).map(Arc::new)
    }

    /// Builds the model from an explicit URDF and joint-order file.
    pub fn from_files(urdf_path: &Path, order_path: &Path, options: &ModelOptions) -> Result<G1Model> {
        let urdf_err = |message: String| SimError::Urdf { path: urdf_path.to_path_buf(), message };
        let text = read(urdf_path)?;
        let mesh_dir = urdf_path.parent().unwrap_or(Path::new("."));
        let load = |converter: MeshConverter| {
            let loader = UrdfLoaderOptions {
                mesh_converter: Some(converter),
                squeeze_empty_fixed_links: false,
                ..UrdfLoaderOptions::default()
            };
            UrdfRobot::from_str(&text, loader, mesh_dir).map_err(|e| urdf_err(format!("{e:#}")))
        };
        let (loaded, urdf) = load(MeshConverter::Aabb)?;
        let (loaded_obb, _) = load(MeshConverter::Obb)?;
        let tree = tree::build(&urdf).map_err(urdf_err)?;
        let order =
            physhsi_assets::joints::parse_joint_ids(&read(order_path)?).map_err(|(line, reason)| {
                SimError::JointOrder {
                    path: order_path.to_path_buf(),
                    message: format!("line {line}: {reason}"),
                }
            })?;
        if order.len() != NUM_JOINTS {
            return Err(SimError::JointOrder {
                path: order_path.to_path_buf(),
                message: format!("expected {NUM_JOINTS} joints, found {}", order.len()),
            });
        }
        if tree.joints.len() != NUM_JOINTS {
            return Err(urdf_err(format!(
                "expected {NUM_JOINTS} revolute joints, found {}",
                tree.joints.len()
            )));
        }
        let mut joints = Vec::with_capacity(NUM_JOINTS);
        for (i, name) in order.iter().enumerate() {
            let (ti, node) =
                tree.joints.iter().enumerate().find(|(_, j)| &j.name == name).ok_or_else(|| {
                    SimError::JointOrder {
                        path: order_path.to_path_buf(),
                        message: format!("joint {i} `{name}` is not a revolute joint of the URDF"),
                    }
                })?;
            if ti != i {
                return Err(SimError::JointOrder {
                    path: order_path.to_path_buf(),
                    message: format!("joint {i} `{name}` is joint {ti} in the URDF's depth-first order"),
                });
            }
            let (kp, kd) = gains::gains_for(name)
                .ok_or_else(|| urdf_err(format!("joint `{name}` matches no gain group")))?;
            if node.effort.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
                || node.lower.partial_cmp(&node.upper) != Some(std::cmp::Ordering::Less)
            {
                return Err(urdf_err(format!(
                    "joint `{name}`: expected effort > 0 and lower < upper, found effort {}, limits [{}, {}]",
                    node.effort, node.lower, node.upper
                )));
            }
            joints.push(JointSpec {
                name: name.clone(),
                kp,
                kd,
                effort: node.effort,
                lower: node.lower,
                upper: node.upper,
                velocity_limit: node.velocity,
            });
        }
        let standing = std::array::from_fn(|i| gains::standing_default(&joints[i].name));
        let seated = std::array::from_fn(|i| gains::seated_default(&joints[i].name));
        let colliders = collision::select(&tree, &[&loaded, &loaded_obb], &urdf).map_err(urdf_err)?;
        let link_frames = Link::ALL
            .iter()
            .map(|l| {
                tree.frames
                    .get(l.urdf_name())
                    .map(|f| (f.body, f.pose))
                    .ok_or_else(|| urdf_err(format!("named link `{}` not found", l.urdf_name())))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(G1Model { tree, joints, standing, seated, colliders, link_frames, options: *options })
    }

    /// The 29 joints in `joint_id.txt` order.
    pub fn joints(&self) -> &[JointSpec] {
        &self.joints
    }

    /// Index of a joint by URDF name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// kp per joint.
    pub fn kp(&self) -> JointArray {
        std::array::from_fn(|i| self.joints[i].kp)
    }

    /// kd per joint.
    pub fn kd(&self) -> JointArray {
        std::array::from_fn(|i| self.joints[i].kd)
    }

    /// Effort (torque) limit per joint.
    pub fn effort_limits(&self) -> JointArray {
        std::array::from_fn(|i| self.joints[i].effort)
    }

    /// Lower position limit per joint.
    pub fn lower_limits(&self) -> JointArray {
        std::array::from_fn(|i| self.joints[i].lower)
    }

    /// Upper position limit per joint.
    pub fn upper_limits(&self) -> JointArray {
        std::array::from_fn(|i| self.joints[i].upper)
    }

    /// A default pose (the PD target for a zero action).
    pub fn default_pose(&self, which: DefaultPose) -> JointArray {
        match which {
            DefaultPose::Standing => self.standing,
            DefaultPose::Seated => self.seated,
        }
    }

    /// Total mass (kg) of all links.
    pub fn total_mass(&self) -> f32 {
        self.tree.bodies.iter().map(|b| b.mass.mass()).sum()
    }

    /// Mass properties of each moving body (pelvis first), merged fixed links included.
    pub(crate) fn body_mass(&self, body: usize) -> MassProperties {
        self.tree.bodies[body].mass
    }

    /// Number of moving bodies (pelvis + one per joint).
    pub fn num_bodies(&self) -> usize {
        self.tree.bodies.len()
    }

    /// The robot's collision boxes.
    pub fn colliders(&self) -> &[RobotCollider] {
        &self.colliders
    }

    /// Pose of a named link relative to the pelvis when every joint is at `q` (forward kinematics
    /// computed from the URDF chain, independent of the physics engine).
    pub fn link_pose_in_pelvis(&self, link: Link, q: &JointArray) -> (Vec3, Quat) {
        let (body, local) = self.link_frames[link as usize];
        pose_na(&(self.body_pose_in_pelvis(body, q) * local))
    }

    /// Pose of a moving body relative to the pelvis at joint positions `q`.
    pub(crate) fn body_pose_in_pelvis(&self, body: usize, q: &JointArray) -> Pose {
        // Body b > 0 is the child of joint b − 1, and joint order is `joint_id.txt` order
        // (both checked at load), so the chain is walked by index.
        let mut chain = Vec::new();
        let mut b = body;
        while b != 0 {
            let joint = &self.tree.joints[b - 1];
            chain.push((b - 1, joint));
            b = joint.parent_body;
        }
        let mut pose = Pose::IDENTITY;
        for (j, joint) in chain.into_iter().rev() {
            pose = pose
                * joint.origin
                * Pose::from_rotation(rapier3d::math::Rotation::from_axis_angle(joint.axis, q[j]));
        }
        pose
    }

    /// Joint torques (N·m) that hold the robot statically at `q` against gravity `g` (m/s²)
    /// with the pelvis fixed and upright: τ_j = −axis_j · Σ_b (c_b − p_j) × m_b·(0, 0, −g) over the
    /// bodies b below joint j. Computed from the URDF alone, independent of the physics engine.
    pub fn gravity_holding_torques(&self, q: &JointArray, g: f32) -> JointArray {
        let poses: Vec<Pose> = (0..self.num_bodies()).map(|b| self.body_pose_in_pelvis(b, q)).collect();
        let weight = rapier3d::math::Vector::new(0.0, 0.0, -g);
        std::array::from_fn(|j| {
            let joint_pose = poses[j + 1];
            let axis = joint_pose.rotation * self.tree.joints[j].axis;
            let mut moment = rapier3d::math::Vector::ZERO;
            for (b, pose) in poses.iter().enumerate().skip(1) {
                if self.is_below(b, j + 1) {
                    let m = self.tree.bodies[b].mass;
                    let com = pose.transform_point(m.local_com);
                    moment += (com - joint_pose.translation).cross(weight * m.mass());
                }
            }
            -axis.dot(moment)
        })
    }

    /// Whether body `b` is `ancestor` or lies below it in the tree.
    fn is_below(&self, mut b: usize, ancestor: usize) -> bool {
        loop {
            if b == ancestor {
                return true;
            }
            if b == 0 {
                return false;
            }
            b = self.tree.joints[b - 1].parent_body;
        }
    }

    /// Lowest point (z, pelvis frame) of the robot's collision boxes at joint positions `q`.
    pub fn lowest_point_in_pelvis(&self, q: &JointArray) -> f32 {
        let mut lowest = f32::INFINITY;
        for c in &self.colliders {
            let pose = self.body_pose_in_pelvis(c.body, q) * c.pose;
            for corner in 0..8 {
                let s = |bit: usize| if corner & bit == 0 { -1.0 } else { 1.0 };
                let local = rapier3d::math::Vector::new(
                    s(1) * c.half_extents.x,
                    s(2) * c.half_extents.y,
                    s(4) * c.half_extents.z,
                );
                lowest = lowest.min(vec_na(pose.transform_point(local)).z);
            }
        }
        lowest
    }
}
