//! Robot placement at an episode start: the default reset and reference-state initialization.
//!
//! Default reset (spec §1.3): root velocities U(±0.5) per component, joints at the default pose
//! plus U(±0.1), joint velocities 0. Reference state (spec §5.1): the clip's root pose and
//! joints (+ U(±0.1)), the clip's joint velocities, and root velocities replaced by U(±0.2).
//! Tasks choose which one to use (hybrid RSI) and where. Noisy joints are clipped to the soft
//! limits (90 % of the range), as the release does.

use crate::task::kit::random::symmetric;
use crate::task::{JointVec, NUM_JOINTS};
use physhsi_math::{Quat, Vec3};
use physhsi_motion::library::MotionState;
use physhsi_sim::{RobotStateWrite, World};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Randomization of the robot's initial state (`[env.reset]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResetConfig {
    /// Default reset: each root linear and angular velocity component ~ U(±this).
    pub default_root_velocity: f32,
    /// Reference-state reset: each root velocity component ~ U(±this) (the clip's is discarded).
    pub reference_root_velocity: f32,
    /// Joint position offset ~ U(±this) added to the default pose or the clip's joints.
    pub joint_noise: f32,
    /// The noisy joints are clipped to this fraction of each joint's range about its midpoint
    /// (the release's soft limits, 0.9; spec §1.3).
    pub joint_soft_limit: f32,
}

impl Default for ResetConfig {
    fn default() -> Self {
        Self {
            default_root_velocity: 0.5,
            reference_root_velocity: 0.2,
            joint_noise: 0.1,
            joint_soft_limit: 0.9,
        }
    }
}

fn uniform_vec(rng: &mut impl Rng, half: f32) -> Vec3 {
    Vec3::new(symmetric(rng, half), symmetric(rng, half), symmetric(rng, half))
}

/// `base` plus U(±`half`) per joint, clipped to the soft range (`soft` of each joint's range
/// about its midpoint).
pub fn noisy_joints(base: &[f32], world: &World, half: f32, soft: f32, rng: &mut impl Rng) -> JointVec {
    let model = world.model();
    let (lo, hi) = (model.lower_limits(), model.upper_limits());
    let mut q = [0.0; NUM_JOINTS];
    for j in 0..NUM_JOINTS {
        let noise = symmetric(rng, half);
        let (mid, r) = (0.5 * (lo[j] + hi[j]), 0.5 * soft * (hi[j] - lo[j]));
        q[j] = (base[j] + noise).clamp(mid - r, mid + r);
    }
    q
}

/// The release's default start of the standing tasks (spec §1.3): the pelvis `height` above the
/// env origin, facing −x (yaw 180°).
pub fn default_root(height: f32) -> (Vec3, Quat) {
    (Vec3::new(0.0, 0.0, height), physhsi_motion::objects::yaw_quat(std::f32::consts::PI))
}

/// The default reset state: pelvis at `root_pos` with `root_rot`, the world's default pose.
pub fn default_state(
    world: &World,
    root_pos: Vec3,
    root_rot: Quat,
    cfg: &ResetConfig,
    rng: &mut impl Rng,
) -> RobotStateWrite {
    let q = noisy_joints(world.default_pose(), world, cfg.joint_noise, cfg.joint_soft_limit, rng);
    RobotStateWrite {
        root_pos,
        root_rot,
        lin_vel: uniform_vec(rng, cfg.default_root_velocity),
        ang_vel: uniform_vec(rng, cfg.default_root_velocity),
        q,
        qd: [0.0; NUM_JOINTS],
    }
}

/// A motion-library state written as it is: the clip's root pose and velocities, joints and
/// joint velocities, no noise (for checks against the data).
pub fn exact_state(state: &MotionState) -> RobotStateWrite {
    let (mut q, mut qd) = ([0.0; NUM_JOINTS], [0.0; NUM_JOINTS]);
    q.copy_from_slice(&state.joint_pos);
    qd.copy_from_slice(&state.joint_vel);
    RobotStateWrite {
        root_pos: state.root_pos,
        root_rot: state.root_rot,
        lin_vel: state.lin_vel,
        ang_vel: state.ang_vel,
        q,
        qd,
    }
}

/// The reference-state reset for a motion-library state (already re-grounded by the library),
/// shifted horizontally by `offset`.
pub fn reference_state(
    world: &World,
    state: &MotionState,
    offset: Vec3,
    cfg: &ResetConfig,
    rng: &mut impl Rng,
) -> RobotStateWrite {
    let q = noisy_joints(&state.joint_pos, world, cfg.joint_noise, cfg.joint_soft_limit, rng);
    let mut qd = [0.0; NUM_JOINTS];
    for (d, s) in qd.iter_mut().zip(&state.joint_vel) {
        *d = *s;
    }
    RobotStateWrite {
        root_pos: state.root_pos + offset,
        root_rot: state.root_rot,
        lin_vel: uniform_vec(rng, cfg.reference_root_velocity),
        ang_vel: uniform_vec(rng, cfg.reference_root_velocity),
        q,
        qd,
    }
}
