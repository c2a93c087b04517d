//! What the runtime exchanges with a robot, real or simulated: its state, the localization of
//! the pelvis and the scene objects, and motor commands — independent of the transport (DDS to
//! a G1, or a simulated robot in the same process).

use crate::task::{EstimateState, JointVec, Pose};
use physhsi_math::{Quat, Vec3};
pub use physhsi_sim::MotorCommand;
use std::sync::Arc;
use std::time::Duration;

/// The operator's buttons on the robot's wireless remote that the runtime reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RemoteButtons {
    /// "select": stop (damping, the episode ends).
    pub stop: bool,
    /// "start": begin a new episode.
    pub start: bool,
}

/// One state message of the robot, in the project's joint order.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotReading {
    /// When it was received, on the runtime's clock.
    pub received: Duration,
    /// Joint positions (rad).
    pub q: JointVec,
    /// Joint velocities (rad/s).
    pub qd: JointVec,
    /// Estimated joint torques (N·m).
    pub tau_est: JointVec,
    /// Pelvis orientation from the IMU (pelvis to world).
    pub imu_rot: Quat,
    /// Pelvis angular velocity from the IMU, pelvis frame (rad/s).
    pub gyro: Vec3,
    /// The remote's buttons.
    pub buttons: RemoteButtons,
}

/// A scene object as the localization reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalizedObject {
    /// The task's name of the object (`chair`, `bed`, …).
    pub name: String,
    /// Pose of its centre in the odometry frame.
    pub pose: Pose,
    /// Half extents of its box (m).
    pub half_extents: Vec3,
    /// How the pose was obtained: `None` for a pose straight from the world (the simulator's
    /// truth), which the runtime passes through the task's training-time perception mask; the
    /// estimator's state for a perception estimate, which the policy gets as it is.
    pub estimate: Option<EstimateState>,
}

/// The pelvis and the scene objects in the odometry frame (LiDAR odometry and AprilTags through
/// the [`super::perception_node::PerceptionNode`], or the simulator's truth).
#[derive(Debug, Clone, PartialEq)]
pub struct Localization {
    /// When it was received, on the runtime's clock.
    pub received: Duration,
    /// Pelvis pose.
    pub pelvis: Pose,
    /// The objects found.
    pub objects: Vec<LocalizedObject>,
}

/// Where motor commands go. Shared by the control loop and the watchdog, so the watchdog can
/// damp the motors while the loop is stuck.
pub trait CommandSink: Send + Sync {
    /// Sends one command to every motor.
    fn send(&self, cmd: &MotorCommand) -> anyhow::Result<()>;
}

/// A robot the runtime controls.
pub trait RobotLink: Send {
    /// The newest state received since the robot started, if any (older ones are dropped).
    fn latest_state(&mut self) -> Option<RobotReading>;
    /// The newest localization, if any.
    fn latest_localization(&mut self) -> Option<Localization>;
    /// The command channel.
    fn commands(&self) -> Arc<dyn CommandSink>;
}

/// Damping mode: every motor at kp = 0 and the same kd, no target motion, no torque.
pub fn damping(kd: f32) -> MotorCommand {
    let mut cmd = MotorCommand::disabled();
    cmd.kd = [kd; crate::task::NUM_JOINTS];
    cmd
}

/// PD position targets `q` with the gains `kp`, `kd`.
pub fn position_command(q: &JointVec, kp: &JointVec, kd: &JointVec) -> MotorCommand {
    MotorCommand { q: *q, kp: *kp, kd: *kd, ..MotorCommand::disabled() }
}

/// Whether a command is damping (no position gain on any motor).
pub fn is_damping(cmd: &MotorCommand) -> bool {
    cmd.kp.iter().all(|&k| k == 0.0)
}
