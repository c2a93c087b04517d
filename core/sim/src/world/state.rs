//! What a world reports about the robot and what can be written into it.

use crate::model::JointArray;
use physhsi_math::{Quat, Vec3};

/// The robot's state after a step.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotState {
    /// Pelvis position (world).
    pub root_pos: Vec3,
    /// Pelvis orientation (world).
    pub root_rot: Quat,
    /// Velocity of the pelvis frame origin, world frame (m/s).
    pub lin_vel_world: Vec3,
    /// Pelvis angular velocity, world frame (rad/s).
    pub ang_vel_world: Vec3,
    /// Velocity of the pelvis frame origin in the pelvis frame.
    pub lin_vel_base: Vec3,
    /// Pelvis angular velocity in the pelvis frame.
    pub ang_vel_base: Vec3,
    /// Gravity direction (unit, −z world) in the pelvis frame.
    pub projected_gravity: Vec3,
    /// Joint positions (rad).
    pub q: JointArray,
    /// Joint velocities (rad/s).
    pub qd: JointArray,
    /// Torque applied on the last substep (N·m).
    pub tau: JointArray,
    /// The last substep's torque before clipping to the effort limits (N·m).
    pub tau_raw: JointArray,
    /// Largest |τ| of each joint over the substeps of the last control step (N·m).
    pub max_abs_tau: JointArray,
}

/// A full robot state to write into a world (reset, reference state initialization).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotStateWrite {
    /// Pelvis position (world).
    pub root_pos: Vec3,
    /// Pelvis orientation (world).
    pub root_rot: Quat,
    /// Velocity of the pelvis frame origin, world frame.
    pub lin_vel: Vec3,
    /// Pelvis angular velocity, world frame.
    pub ang_vel: Vec3,
    /// Joint positions.
    pub q: JointArray,
    /// Joint velocities.
    pub qd: JointArray,
}

/// Pose and velocity of a scene object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectState {
    /// Centre position (world).
    pub pos: Vec3,
    /// Orientation (world).
    pub rot: Quat,
    /// Linear velocity of the centre (world).
    pub lin_vel: Vec3,
    /// Angular velocity (world).
    pub ang_vel: Vec3,
    /// Whether the object takes part in the simulation.
    pub enabled: bool,
}
