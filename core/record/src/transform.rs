//! Frame transforms (`foxglove.FrameTransform`): the pose of a child frame in its parent.

use foxglove::messages::FrameTransform;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::convert::{
    quaternion_from_foxglove, quaternion_to_foxglove, vector_from_foxglove, vector_to_foxglove,
};
use crate::error::Result;
use crate::time::Time;

/// The pose of frame `child` in frame `parent`: a point `p` in `child` is
/// `rotation · p + translation` in `parent`. Metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Transform {
    /// Parent frame name.
    pub parent: String,
    /// Child frame name.
    pub child: String,
    /// Position of the child's origin in the parent frame, metres.
    pub translation: Vector3<f32>,
    /// Orientation of the child frame in the parent frame.
    pub rotation: UnitQuaternion<f32>,
}

impl Transform {
    /// The transform placing `child` at `pose` in `parent`.
    pub fn new(parent: impl Into<String>, child: impl Into<String>, pose: &Isometry3<f32>) -> Self {
        Transform {
            parent: parent.into(),
            child: child.into(),
            translation: pose.translation.vector,
            rotation: pose.rotation,
        }
    }

    /// The child's pose in the parent as an isometry.
    pub fn pose(&self) -> Isometry3<f32> {
        Isometry3::from_parts(Translation3::from(self.translation), self.rotation)
    }

    /// The Foxglove message, stamped `time`.
    pub fn to_foxglove(&self, time: Time) -> FrameTransform {
        FrameTransform {
            timestamp: Some(time.to_foxglove()),
            parent_frame_id: self.parent.clone(),
            child_frame_id: self.child.clone(),
            translation: Some(vector_to_foxglove(&self.translation)),
            rotation: Some(quaternion_to_foxglove(&self.rotation)),
        }
    }

    /// Reads a Foxglove transform back (missing translation = 0, missing rotation = identity).
    pub fn from_foxglove(message: &FrameTransform) -> Result<Self> {
        Ok(Transform {
            parent: message.parent_frame_id.clone(),
            child: message.child_frame_id.clone(),
            translation: message
                .translation
                .as_ref()
                .map(vector_from_foxglove)
                .unwrap_or_else(Vector3::zeros),
            rotation: match &message.rotation {
                Some(q) => quaternion_from_foxglove(q)?,
                None => UnitQuaternion::identity(),
            },
        })
    }
}
