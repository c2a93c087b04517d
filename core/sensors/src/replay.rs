//! `physhsi perception replay log.mcap`: the estimator run offline on a recorded robot log.
//!
//! Input (Foxglove schemas, the topic names of `physhsi_record::topics` by default):
//! * head-camera images, `foxglove.RawImage` with `mono8`/`8UC1` pixels;
//! * odometry, `foxglove.Odometry`: the pose of the base (pelvis) in the odometry frame. The
//!   first sample defines `b_0`: every pose is re-expressed relative to it, so the coarse
//!   position is given in the base frame at the first odometry message;
//! * optionally a `foxglove.CameraCalibration` (the first one is used; otherwise the D455
//!   defaults).
//!
//! Message timestamps are used when present, else the MCAP log time. The camera pose in the base
//! comes from the mount (paper or release) on `torso_link` with the waist joints at zero; a log
//! with joint states would need forward kinematics here (not done yet).
//!
//! Output: an MCAP with the estimate after every odometry message, as `foxglove.PoseInFrame` in
//! the `pelvis` frame on `/perception/object_estimate` and as JSON (`state`, `age_s`, position,
//! xyzw orientation) on `/perception/object_estimate/state`.

use crate::rig::torso_in_base_neutral;
use anyhow::Context;
use nalgebra::Vector3;
use physhsi_perception::camera::{CameraMount, PinholeCamera};
use physhsi_perception::detect::{DetectorBackend, GrayImage, TagDetector};
use physhsi_perception::estimator::{CoarseToFineEstimator, EstimatorConfig, ObjectEstimate, ObjectMotion};
use physhsi_perception::odometry::OdometrySample;
use physhsi_perception::se3::{Pose, relative};
use physhsi_record::messages::{CameraCalibration, Odometry, RawImage};
use physhsi_record::{JsonSchema, Mono8Image, PinholeIntrinsics, Recorder, RecordingReader, Time, topics};
use std::path::{Path, PathBuf};

/// Topic of the estimate records (JSON).
pub const STATE_TOPIC: &str = "/perception/object_estimate/state";
/// Frame the estimated pose is expressed in.
pub const BASE_FRAME: &str = "pelvis";

/// Options of `physhsi perception replay`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {
    /// The recorded log (MCAP).
    pub log: PathBuf,
    /// Where to write the estimates (default: `<log>.estimates.mcap`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Coarse object position in the base frame at the first odometry message, "x,y,z" metres.
    #[arg(long, value_parser = parse_vec3)]
    pub coarse: Vector3<f32>,
    /// The object's tag36h11 id.
    #[arg(long, default_value_t = 0)]
    pub tag_id: u32,
    /// Edge of the tag's black square (metres).
    #[arg(long, default_value_t = 0.15)]
    pub tag_size: f32,
    /// The object can be carried (masked within ε when out of view).
    #[arg(long)]
    pub dynamic: bool,
    /// Release values: 49.3° mount, ε = 0.65 m.
    #[arg(long)]
    pub official: bool,
    /// Image topic.
    #[arg(long, default_value = topics::CAMERA_IMAGE)]
    pub image_topic: String,
    /// Odometry topic.
    #[arg(long, default_value = topics::ODOMETRY)]
    pub odometry_topic: String,
    /// Calibration topic (optional in the log).
    #[arg(long, default_value = topics::CAMERA_CALIBRATION)]
    pub calibration_topic: String,
}

/// Parses "x,y,z" into a vector.
pub fn parse_vec3(s: &str) -> Result<Vector3<f32>, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let values: Result<Vec<f32>, _> = parts.iter().map(|p| p.parse::<f32>()).collect();
    match values {
        Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => Ok(Vector3::new(v[0], v[1], v[2])),
        _ => Err(format!("`{s}`: expected three finite numbers \"x,y,z\" in metres")),
    }
}

/// The JSON record written for each estimate.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EstimateRecord {
    /// Seconds (log clock).
    pub stamp_s: f64,
    /// `coarse`, `fine`, `propagated` or `masked`.
    pub state: String,
    /// Seconds since the pose's source measurement.
    pub age_s: f64,
    /// Object position in the base frame (metres).
    pub position_m: [f32; 3],
    /// Object orientation in the base frame (x, y, z, w).
    pub orientation_xyzw: [f32; 4],
}

const RECORD_SCHEMA: &str = r#"{"type":"object","properties":{"stamp_s":{"type":"number"},"state":{"type":"string","enum":["coarse","fine","propagated","masked"]},"age_s":{"type":"number"},"position_m":{"type":"array","items":{"type":"number"},"minItems":3,"maxItems":3},"orientation_xyzw":{"type":"array","items":{"type":"number"},"minItems":4,"maxItems":4}},"required":["stamp_s","state","age_s","position_m","orientation_xyzw"]}"#;

enum Event {
    Odometry(f64, Pose),
    Image(f64, GrayImage),
}

impl Event {
    fn stamp(&self) -> f64 {
        match self {
            Self::Odometry(t, _) | Self::Image(t, _) => *t,
        }
    }
}

fn stamp_of(header: Option<&physhsi_record::messages::Timestamp>, log_time: Time) -> f64 {
    header.map_or(log_time, Time::from_foxglove).as_secs_f64()
}

/// Reads the log's odometry and images as one time-ordered event list, and its calibration.
fn read_log(args: &ReplayArgs) -> anyhow::Result<(Vec<Event>, Option<PinholeCamera>)> {
    let reader = RecordingReader::open(&args.log)
        .with_context(|| format!("cannot read the log {}", args.log.display()))?;
    let mut events = Vec::new();
    let mut first: Option<Pose> = None;
    for m in reader.messages::<Odometry>(&args.odometry_topic)? {
        let m = m?;
        let sample = physhsi_record::OdometrySample::from_foxglove(&m.message)?;
        let base_0 = *first.get_or_insert(sample.pose);
        let t = stamp_of(m.message.timestamp.as_ref(), m.log_time);
        events.push(Event::Odometry(t, relative(&base_0, &sample.pose)));
    }
    for m in reader.messages::<RawImage>(&args.image_topic)? {
        let m = m?;
        let image = Mono8Image::from_raw_image(&m.message)?;
        let t = stamp_of(m.message.timestamp.as_ref(), m.log_time);
        events.push(Event::Image(t, GrayImage::new(image.width, image.height, image.pixels)?));
    }
    if first.is_none() {
        anyhow::bail!(
            "{}: no odometry on `{}`; the estimator needs odometry",
            args.log.display(),
            args.odometry_topic
        );
    }
    // Odometry before images at equal stamps, then by time (stable).
    events.sort_by(|a, b| {
        a.stamp()
            .total_cmp(&b.stamp())
            .then_with(|| matches!(a, Event::Image(..)).cmp(&matches!(b, Event::Image(..))))
    });
    let calibration = if reader.channels().iter().any(|c| c.topic == args.calibration_topic) {
        reader
            .messages::<CameraCalibration>(&args.calibration_topic)?
            .next()
            .transpose()?
            .map(|m| -> anyhow::Result<PinholeCamera> {
                let k = PinholeIntrinsics::from_calibration(&m.message)?;
                Ok(PinholeCamera {
                    width: k.width,
                    height: k.height,
                    fx: k.fx as f32,
                    fy: k.fy as f32,
                    cx: k.cx as f32,
                    cy: k.cy as f32,
                }
                .validated()?)
            })
            .transpose()?
    } else {
        None
    };
    Ok((events, calibration))
}

/// The default output path: `<log>.estimates.mcap` next to the log.
pub fn default_output(log: &Path) -> PathBuf {
    log.with_extension("estimates.mcap")
}

/// Runs the replay and returns the estimates written (stamp, estimate).
pub fn replay(args: &ReplayArgs) -> anyhow::Result<Vec<(f64, ObjectEstimate)>> {
    let (events, calibration) = read_log(args)?;
    let camera = calibration.unwrap_or_else(PinholeCamera::d455);
    let mount = if args.official { CameraMount::release() } else { CameraMount::paper() };
    let camera_in_base = mount.camera_in_base(&torso_in_base_neutral());
    let motion = if args.dynamic { ObjectMotion::Dynamic } else { ObjectMotion::Static };
    let config = if args.official {
        EstimatorConfig::release(motion, Pose::identity())
    } else {
        EstimatorConfig::paper(motion, Pose::identity())
    };
    let start = events.first().map_or(0.0, Event::stamp);
    let mut estimator = CoarseToFineEstimator::new(config, args.coarse, start)?;
    let mut detector = TagDetector::new(DetectorBackend::Kornia, camera, args.tag_size)?;
    let out = args.out.clone().unwrap_or_else(|| default_output(&args.log));
    let mut rec = Recorder::create(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let schema = JsonSchema::new("physhsi.ObjectEstimate", RECORD_SCHEMA)?;
    let mut written = Vec::new();
    for event in events {
        match event {
            Event::Image(t, image) => {
                let found = detector.detect(&image)?.into_iter().find(|d| d.id == args.tag_id);
                estimator.push_frame(t, &camera_in_base, found.as_ref().map(|d| &d.tag_in_camera))?;
            }
            Event::Odometry(t, pose) => {
                estimator.push_odometry(OdometrySample::new(t, pose)?)?;
                let e = estimator.estimate(t)?;
                let time = Time::from_secs_f64(t)?;
                rec.pose(topics::OBJECT_ESTIMATE, time, BASE_FRAME, &e.pose)?;
                let record = EstimateRecord {
                    stamp_s: t,
                    state: e.state.name().to_owned(),
                    age_s: e.age,
                    position_m: e.pose.translation.vector.into(),
                    orientation_xyzw: physhsi_math::quat_to_xyzw(&e.pose.rotation),
                };
                rec.log_json(STATE_TOPIC, time, &schema, &record)?;
                written.push((t, e));
            }
        }
    }
    rec.finish()?;
    Ok(written)
}
