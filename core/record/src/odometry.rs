//! Odometry samples (`foxglove.Odometry`): pose and velocity of a body frame in a reference
//! frame, as produced by LiDAR odometry on the robot or the simulated drifting odometry.

use foxglove::messages::Odometry;
use nalgebra::{Isometry3, Vector3};

use crate::convert::{pose_from_foxglove, pose_to_foxglove, vector_from_foxglove, vector_to_foxglove};
use crate::error::Result;
use crate::time::Time;

/// One odometry estimate. Velocities are expressed in the body frame (Foxglove's convention).
#[derive(Clone, Debug, PartialEq)]
pub struct OdometrySample {
    /// Reference frame, e.g. `odom` (the robot's start frame `base_0`).
    pub frame_id: String,
    /// The moving frame, e.g. `pelvis`.
    pub body_frame_id: String,
    /// Pose of the body in the reference frame, metres.
    pub pose: Isometry3<f32>,
    /// Linear velocity in the body frame, m/s.
    pub linear_velocity: Vector3<f32>,
    /// Angular velocity in the body frame, rad/s.
    pub angular_velocity: Vector3<f32>,
}

impl OdometrySample {
    /// The Foxglove message, stamped `time`; covariances are left empty (unknown).
    pub fn to_foxglove(&self, time: Time) -> Odometry {
        Odometry {
            timestamp: Some(time.to_foxglove()),
            frame_id: self.frame_id.clone(),
            body_frame_id: self.body_frame_id.clone(),
            pose: Some(pose_to_foxglove(&self.pose)),
            linear_velocity: Some(vector_to_foxglove(&self.linear_velocity)),
            angular_velocity: Some(vector_to_foxglove(&self.angular_velocity)),
            ..Odometry::default()
        }
    }

    /// Reads a Foxglove odometry message back (missing parts are zero / identity).
    pub fn from_foxglove(message: &Odometry) -> Result<Self> {
        let vector = |v: &Option<foxglove::messages::Vector3>| {
            v.as_ref().map(vector_from_foxglove).unwrap_or_else(Vector3::zeros)
        };
        Ok(OdometrySample {
            frame_id: message.frame_id.clone(),
            body_frame_id: message.body_frame_id.clone(),
            pose: match &message.pose {
                Some(pose) => pose_from_foxglove(pose)?,
                None => Isometry3::identity(),
            },
            linear_velocity: vector(&message.linear_velocity),
            angular_velocity: vector(&message.angular_velocity),
        })
    }
}
