//! The robot-side geometry the simulated sensors need without the simulator: where the torso and
//! the head camera are relative to the base (pelvis), and whether a tag can appear in a frame.

use nalgebra::{UnitQuaternion, Vector3};
use physhsi_perception::camera::{CameraMount, PinholeCamera};
use physhsi_perception::se3::{Pose, pose_from};
use physhsi_perception::tag::TagLayout;

/// `torso_link` origin in the pelvis frame with the three waist joints at zero (G1 URDF:
/// `waist_yaw_joint` at the pelvis origin, `waist_roll_joint` at (−0.0039635, 0, 0.044),
/// `waist_pitch_joint` at the roll link's origin).
pub const TORSO_IN_PELVIS: [f32; 3] = [-0.0039635, 0.0, 0.044];

/// `T_b^torso` with the waist joints at zero.
pub fn torso_in_base_neutral() -> Pose {
    pose_from(Vector3::from(TORSO_IN_PELVIS), UnitQuaternion::identity())
}

/// The head camera: its model and its mount on the torso.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadCamera {
    /// Intrinsics and image size.
    pub model: PinholeCamera,
    /// Mount on `torso_link`.
    pub mount: CameraMount,
}

impl HeadCamera {
    /// `T_b^c` for a torso pose from forward kinematics.
    pub fn camera_in_base(&self, torso_in_base: &Pose) -> Pose {
        self.mount.camera_in_base(torso_in_base)
    }

    /// Whether a tag (world pose `tag_in_world`, its z axis the outward normal of its printed
    /// side) faces a camera at `camera_in_world` and every corner projects inside the image, at
    /// least 5 cm in front of the camera. A frame for which this is false cannot contain a
    /// complete tag, so it need not be rendered to know that it yields no detection.
    pub fn frames_whole_tag(&self, camera_in_world: &Pose, tag: &TagLayout, tag_in_world: &Pose) -> bool {
        let normal = tag_in_world.rotation * nalgebra::Vector3::z();
        let faces = (camera_in_world.translation.vector - tag_in_world.translation.vector).dot(&normal) > 0.0;
        faces
            && tag.corners_in(tag_in_world).iter().all(|c| {
                let p = camera_in_world.inverse_transform_point(c);
                p.z > 0.05 && self.model.project(&p).is_some_and(|px| self.model.contains(&px))
            })
    }
}
