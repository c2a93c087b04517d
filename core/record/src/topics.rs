//! The project's conventional topic and frame names (see `docs/recording.md`), so that every
//! recording of the project opens with the same Foxglove layout.

/// Frame transforms of every link and object (`foxglove.FrameTransforms`).
pub const TF: &str = "/tf";
/// Scene objects: floor, platforms, chairs, beds, boxes (`foxglove.SceneUpdate`).
pub const SCENE: &str = "/scene";
/// The robot's collision shapes, frame-locked to its link frames (`foxglove.SceneUpdate`).
pub const ROBOT_COLLISION: &str = "/robot/collision";
/// Head-camera grayscale image (`foxglove.RawImage`, `mono8`).
pub const CAMERA_IMAGE: &str = "/camera/image";
/// Head-camera compressed image (`foxglove.CompressedImage`).
pub const CAMERA_IMAGE_COMPRESSED: &str = "/camera/image/compressed";
/// Head-camera calibration (`foxglove.CameraCalibration`).
pub const CAMERA_CALIBRATION: &str = "/camera/calibration";
/// The head camera's pose in the base frame when each frame was taken (`foxglove.FrameTransform`,
/// `pelvis` → `camera`).
pub const CAMERA_POSE_IN_BASE: &str = "/camera/pose_in_base";
/// The objects a perception node tracks: tag, coarse position, tag placement (JSON, once).
pub const PERCEPTION_OBJECTS: &str = "/perception/objects";
/// Robot odometry (`foxglove.Odometry`).
pub const ODOMETRY: &str = "/odometry";
/// The object estimate of the localization module, in the base frame (`foxglove.PoseInFrame`).
pub const OBJECT_ESTIMATE: &str = "/perception/object_estimate";
/// Per-step audit log of states and reward terms (JSON).
pub const AUDIT: &str = "/audit/step";
/// Per-iteration training statistics (JSON).
pub const STATS: &str = "/train/stats";

/// The fixed world frame of a simulation (z up, metres).
pub const WORLD_FRAME: &str = "world";
/// The odometry frame: the robot's base frame at the start of the run (`base_0` in the paper).
pub const ODOM_FRAME: &str = "odom";

/// The name of `frame` of environment `env` in a multi-environment recording: `env{env}/{frame}`.
pub fn env_frame(env: usize, frame: &str) -> String {
    format!("env{env}/{frame}")
}

#[cfg(test)]
mod tests {
    #[test]
    fn env_frames_are_prefixed() {
        assert_eq!(super::env_frame(3, "pelvis"), "env3/pelvis");
    }
}
