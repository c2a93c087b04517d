//! The sensor log: a perception node's inputs as MCAP, in the order the node took them, so that
//! `physhsi perception replay` runs the same estimators on them offline and Foxglove shows them.
//!
//! Topics (Foxglove schemas; names from `physhsi_record::topics`):
//! * `/perception/objects` (JSON, once, at time 0): every tracked object ([`ObjectSpec`]): its
//!   tag, the operator's coarse position in the odometry frame, where the tag sits on it;
//! * `/camera/calibration` (`foxglove.CameraCalibration`, once);
//! * `/odometry` (`foxglove.Odometry`): each sample's pose of the pelvis in the odometry frame,
//!   its header stamped with the measurement time, logged at the time it reached the node;
//! * `/camera/pose_in_base` (`foxglove.FrameTransform`, `pelvis` → `camera`): every camera frame
//!   the node took, stamped with its exposure time and logged when it reached the node;
//! * `/camera/image` (`foxglove.RawImage`, `mono8`): the image of each of those frames that was
//!   rendered, with the same stamp (a frame without an image is one in which no tag could be in
//!   view, so the node was told "no detection").

use anyhow::Context;
use nalgebra::Isometry3;
use physhsi_perception::camera::PinholeCamera;
use physhsi_perception::detect::GrayImage;
use physhsi_perception::odometry::OdometrySample;
use physhsi_record::{JsonSchema, Mono8Image, PinholeIntrinsics, Recorder, Time, Transform, topics};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Frame of the base (the pelvis) in the log.
pub const BASE_FRAME: &str = "pelvis";
/// Frame of the head camera in the log.
pub const CAMERA_FRAME: &str = "camera";

/// A tracked object as the node was set up for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ObjectSpec {
    /// The object's name in the task's scene.
    pub name: String,
    /// Its tag36h11 id.
    pub tag_id: u32,
    /// Edge of the tag's black square (m).
    pub tag_size_m: f32,
    /// Whether it can be carried (masked within the grasp distance when out of view).
    pub dynamic: bool,
    /// The operator's coarse position of its centre in the odometry frame (m).
    pub coarse_in_odometry: [f32; 3],
    /// The tag's position on the object, in the object's frame (m).
    pub tag_position: [f32; 3],
    /// The tag's orientation on the object (x, y, z, w).
    pub tag_orientation_xyzw: [f32; 4],
    /// When the node's estimator started (s, log clock).
    pub start_s: f64,
}

impl ObjectSpec {
    /// The tag's pose on the object.
    pub fn tag_in_object(&self) -> Isometry3<f32> {
        let [x, y, z, w] = self.tag_orientation_xyzw;
        Isometry3::from_parts(
            nalgebra::Translation3::from(nalgebra::Vector3::from(self.tag_position)),
            nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)),
        )
    }
}

/// The objects record (JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ObjectsRecord {
    /// Every tracked object.
    pub objects: Vec<ObjectSpec>,
}

/// Schema name of [`ObjectsRecord`].
pub const OBJECTS_SCHEMA: &str = "physhsi.PerceptionObjects";

/// Writes a sensor log (atomically: the file appears complete when [`SensorLogWriter::finish`]
/// returns).
pub struct SensorLogWriter {
    recorder: Recorder,
}

fn time(secs: f64, what: &str) -> anyhow::Result<Time> {
    Time::from_secs_f64(secs).with_context(|| format!("sensor log: {what} at {secs} s"))
}

impl SensorLogWriter {
    /// Starts a log at `path` for a node with `camera` tracking `objects`.
    pub fn create(path: &Path, camera: &PinholeCamera, objects: Vec<ObjectSpec>) -> anyhow::Result<Self> {
        let mut recorder = Recorder::create(path)
            .with_context(|| format!("cannot create the sensor log {}", path.display()))?;
        let intrinsics = PinholeIntrinsics {
            width: camera.width,
            height: camera.height,
            fx: camera.fx.into(),
            fy: camera.fy.into(),
            cx: camera.cx.into(),
            cy: camera.cy.into(),
        };
        recorder.log(
            topics::CAMERA_CALIBRATION,
            Time::ZERO,
            &intrinsics.to_calibration(Time::ZERO, CAMERA_FRAME)?,
        )?;
        let schema = JsonSchema::derive::<ObjectsRecord>(OBJECTS_SCHEMA)?;
        recorder.log_json(topics::PERCEPTION_OBJECTS, Time::ZERO, &schema, &ObjectsRecord { objects })?;
        Ok(Self { recorder })
    }

    /// An odometry sample that reached the node at `arrival` (s).
    pub fn odometry(&mut self, arrival: f64, sample: &OdometrySample) -> anyhow::Result<()> {
        let message = physhsi_record::OdometrySample {
            frame_id: topics::ODOM_FRAME.to_owned(),
            body_frame_id: BASE_FRAME.to_owned(),
            pose: sample.pose,
            linear_velocity: nalgebra::Vector3::zeros(),
            angular_velocity: nalgebra::Vector3::zeros(),
        }
        .to_foxglove(time(sample.stamp, "odometry sample")?);
        self.recorder.log(topics::ODOMETRY, time(arrival, "odometry arrival")?, &message)?;
        Ok(())
    }

    /// A camera frame taken at `stamp` with the camera at `camera_in_base`, which reached the
    /// node at `arrival`, with its image if one was rendered.
    pub fn frame(
        &mut self,
        arrival: f64,
        stamp: f64,
        camera_in_base: &Isometry3<f32>,
        image: Option<&GrayImage>,
    ) -> anyhow::Result<()> {
        let (at, taken) = (time(arrival, "frame arrival")?, time(stamp, "frame")?);
        let pose = Transform::new(BASE_FRAME, CAMERA_FRAME, camera_in_base).to_foxglove(taken);
        self.recorder.log(topics::CAMERA_POSE_IN_BASE, at, &pose)?;
        if let Some(image) = image {
            let raw = Mono8Image::new(image.width(), image.height(), image.pixels().to_vec())?
                .to_raw_image(taken, CAMERA_FRAME);
            self.recorder.log(topics::CAMERA_IMAGE, at, &raw)?;
        }
        Ok(())
    }

    /// Closes the log and moves it into place.
    pub fn finish(self) -> anyhow::Result<()> {
        self.recorder.finish()?;
        Ok(())
    }
}
