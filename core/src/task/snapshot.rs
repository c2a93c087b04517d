//! The state a task reads after every control step, independent of where it came from.
//!
//! In training a [`Snapshot`] is captured from a simulated world; in deployment it is filled from
//! the robot's state messages and the perception crate. Rewards, terminations, success tests and
//! observations are functions of a snapshot only, so they can be unit-tested on hand-built states
//! and are the same code in simulation and on the robot.

use physhsi_math::{Quat, Vec3, projected_gravity, to_local};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

pub use physhsi_sim::NUM_JOINTS;

/// A vector over the 29 joints, in `config/joint_id.txt` order.
pub type JointVec = [f32; NUM_JOINTS];

/// Pelvis (base) pose and velocity, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BaseState {
    /// Pelvis position (m).
    #[serde(with = "vec3")]
    #[schemars(with = "[f32; 3]")]
    pub pos: Vec3,
    /// Pelvis orientation.
    #[serde(with = "quat_xyzw")]
    #[schemars(with = "[f32; 4]")]
    pub rot: Quat,
    /// Linear velocity in the world frame (m/s).
    #[serde(with = "vec3")]
    #[schemars(with = "[f32; 3]")]
    pub lin_vel: Vec3,
    /// Angular velocity in the world frame (rad/s).
    #[serde(with = "vec3")]
    #[schemars(with = "[f32; 3]")]
    pub ang_vel: Vec3,
}

impl BaseState {
    /// A base at rest at `pos` with orientation `rot`.
    pub fn at_rest(pos: Vec3, rot: Quat) -> Self {
        Self { pos, rot, lin_vel: Vec3::zeros(), ang_vel: Vec3::zeros() }
    }

    /// Linear velocity in the pelvis frame.
    pub fn lin_vel_local(&self) -> Vec3 {
        self.rot.inverse_transform_vector(&self.lin_vel)
    }

    /// Angular velocity in the pelvis frame.
    pub fn ang_vel_local(&self) -> Vec3 {
        self.rot.inverse_transform_vector(&self.ang_vel)
    }

    /// Gravity direction in the pelvis frame.
    pub fn projected_gravity(&self) -> Vec3 {
        projected_gravity(&self.rot)
    }

    /// A world point in the pelvis frame.
    pub fn to_local(&self, world_point: &Vec3) -> Vec3 {
        to_local(&self.pos, &self.rot, world_point)
    }
}

/// `Vec3` as `[x, y, z]`.
mod vec3 {
    use physhsi_math::Vec3;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &Vec3, s: S) -> Result<S::Ok, S::Error> {
        [v.x, v.y, v.z].serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec3, D::Error> {
        <[f32; 3]>::deserialize(d).map(Vec3::from)
    }
}

/// `Quat` as `[x, y, z, w]` (the release's storage order), read back bit-exactly: a quaternion
/// whose norm is not within 1e-3 of 1 is rejected rather than silently renormalized.
mod quat_xyzw {
    use nalgebra::{Quaternion, UnitQuaternion};
    use physhsi_math::{Quat, quat_to_xyzw};
    use serde::{Deserialize, Deserializer, Serialize, Serializer, de::Error};

    pub fn serialize<S: Serializer>(q: &Quat, s: S) -> Result<S::Ok, S::Error> {
        quat_to_xyzw(q).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Quat, D::Error> {
        let [x, y, z, w] = <[f32; 4]>::deserialize(d)?;
        let q = Quaternion::new(w, x, y, z);
        if (q.norm() - 1.0).abs() > 1e-3 {
            return Err(D::Error::custom(format!(
                "quaternion [{x}, {y}, {z}, {w}] is not a unit quaternion"
            )));
        }
        Ok(UnitQuaternion::new_unchecked(q))
    }
}

/// A rigid pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Pose {
    /// Position (m).
    #[serde(with = "vec3")]
    #[schemars(with = "[f32; 3]")]
    pub pos: Vec3,
    /// Orientation.
    #[serde(with = "quat_xyzw")]
    #[schemars(with = "[f32; 4]")]
    pub rot: Quat,
}

impl Pose {
    /// The pose at `pos` with orientation `rot`.
    pub fn new(pos: Vec3, rot: Quat) -> Self {
        Self { pos, rot }
    }

    /// The same pose as an isometry (the perception crate's pose type).
    pub fn to_isometry(&self) -> nalgebra::Isometry3<f32> {
        nalgebra::Isometry3::from_parts(nalgebra::Translation3::from(self.pos), self.rot)
    }

    /// The pose of an isometry.
    pub fn from_isometry(iso: &nalgebra::Isometry3<f32>) -> Self {
        Self { pos: iso.translation.vector, rot: iso.rotation }
    }
}

/// World poses of the links that observations and rewards use.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct KeyLinks {
    /// `left_palm_link`.
    pub left_palm: Pose,
    /// `right_palm_link`.
    pub right_palm: Pose,
    /// `left_ankle_pitch_link` (the "foot" end effector).
    pub left_foot: Pose,
    /// `right_ankle_pitch_link`.
    pub right_foot: Pose,
    /// `mid360_link`, the head end effector.
    pub head: Pose,
    /// `pelvis_contact_link`, the point that should land on a chair.
    pub pelvis_contact: Pose,
    /// `d455_link`, the head camera.
    pub camera: Pose,
    /// `torso_link`.
    pub torso: Pose,
}

impl KeyLinks {
    /// The five end effectors of the paper's proprioception, in order: left palm, right palm,
    /// left foot, right foot, head.
    pub fn end_effectors(&self) -> [Vec3; 5] {
        [self.left_palm.pos, self.right_palm.pos, self.left_foot.pos, self.right_foot.pos, self.head.pos]
    }
}

/// Contact normal-force magnitudes (N) on the bodies that rewards and checks use.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct ContactForces {
    /// Left foot (ankle-roll link).
    pub left_foot: f32,
    /// Right foot (ankle-roll link).
    pub right_foot: f32,
    /// Pelvis.
    pub pelvis: f32,
    /// Left hand.
    pub left_hand: f32,
    /// Right hand.
    pub right_hand: f32,
}

/// A scene object as the task sees it (ground truth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ObjectSnapshot {
    /// The object's name in the scene (`chair`, `box`, `platform`, …).
    pub name: String,
    /// Pose of its centre.
    pub pose: Pose,
    /// Linear velocity (world, m/s).
    #[serde(with = "vec3")]
    #[schemars(with = "[f32; 3]")]
    pub lin_vel: Vec3,
    /// Angular velocity (world, rad/s).
    #[serde(with = "vec3")]
    #[schemars(with = "[f32; 3]")]
    pub ang_vel: Vec3,
    /// Half extents of its box (m).
    #[serde(with = "vec3")]
    #[schemars(with = "[f32; 3]")]
    pub half_extents: Vec3,
    /// Whether it is present in the scene (hidden objects do not collide).
    pub enabled: bool,
}

/// Where the reference clip an episode re-enacts ([`super::TaskEnv::tracked_clip`]) is at this
/// instant, mapped onto the robot's scene: what the reference-tracking shaping term compares the
/// state with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ReferenceTarget {
    /// The clip's joint positions (rad).
    pub q: JointVec,
    /// The clip's pelvis position and heading placed relative to the task's object as the clip
    /// has them relative to its own object (world frame); `None` without an object.
    pub pelvis: Option<ReferencePelvis>,
}

/// A reference pelvis position and heading in the world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ReferencePelvis {
    /// Position (m).
    #[serde(with = "vec3")]
    #[schemars(with = "[f32; 3]")]
    pub pos: Vec3,
    /// Heading (rad).
    pub heading: f32,
}

/// Everything a task may read after a control step. Serialized (the audit log) with vectors as
/// `[x, y, z]` and orientations as `[x, y, z, w]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Snapshot {
    /// Control steps since the episode began.
    pub step: u32,
    /// The stage of the task the episode has reached ([`crate::task::TaskEnv::stage`], read
    /// after [`crate::task::TaskEnv::advance`]; 0 for a task without stages), so that reward
    /// terms can switch on it.
    #[serde(default)]
    pub stage: u32,
    /// Values the task's per-env part publishes to its rewards and observation terms
    /// ([`crate::task::TaskEnv::task_state`], read after [`crate::task::TaskEnv::advance`]),
    /// e.g. the velocity command a locomotion task samples; empty for most tasks.
    #[serde(default)]
    pub task_state: Vec<f32>,
    /// Control period (s), 0.02 at 50 Hz.
    pub dt: f32,
    /// Pelvis state.
    pub base: BaseState,
    /// Joint positions (rad).
    pub q: JointVec,
    /// Joint velocities (rad/s).
    pub qd: JointVec,
    /// Joint velocities one control step earlier (for accelerations).
    pub qd_prev: JointVec,
    /// Torques applied on the last physics substep, after clipping to the effort limits (N·m).
    pub tau: JointVec,
    /// The same torques before clipping (N·m), which the torque-limit penalty reads.
    pub tau_raw: JointVec,
    /// The default joint pose the actions are relative to.
    pub q_default: JointVec,
    /// Action applied in the control step that just ended (what the policy observes next as
    /// its "last action").
    pub action: JointVec,
    /// Action of the step before that.
    pub prev_action: JointVec,
    /// Action two steps back.
    pub prev_prev_action: JointVec,
    /// Key link poses.
    pub links: KeyLinks,
    /// Contact forces on key bodies.
    pub contacts: ContactForces,
    /// Scene objects, in the order the task created them.
    pub objects: Vec<ObjectSnapshot>,
    /// The reference the episode tracks at this instant, when something reads it (a reward
    /// term, `env.reference_max_pelvis_error`) and the episode re-enacts a clip
    /// ([`crate::task::TaskEnv::tracked_clip`]).
    pub reference: Option<ReferenceTarget>,
}

impl Snapshot {
    /// The object named `name`, if the scene has one.
    pub fn object(&self, name: &str) -> Option<&ObjectSnapshot> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// The five end-effector positions in the pelvis frame (15 values), as the paper's
    /// proprioception and discriminator features use them.
    pub fn end_effectors_local(&self) -> [Vec3; 5] {
        self.links.end_effectors().map(|p| self.base.to_local(&p))
    }
}
