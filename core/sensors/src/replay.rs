//! `physhsi perception replay log.mcap`: the estimator run offline on a recorded robot log.
//!
//! Input (Foxglove schemas, the topic names of `physhsi_record::topics` by default):
//! * head-camera images, `foxglove.RawImage` with `mono8`/`8UC1` pixels;
//! * odometry, `foxglove.Odometry`: the pose of the base (pelvis) in the odometry frame;
//! * optionally a `foxglove.CameraCalibration` (the first one is used; otherwise the D455
//!   defaults);
//! * optionally, as a sensor log has them ([`crate::sensor_log`]), the camera's pose in the base
//!   for every frame (`/camera/pose_in_base`; a frame there without an image is one without a
//!   detection) and the tracked objects (`/perception/objects`).
//!
//! What to track: `--object <name>` takes an object of the log's `/perception/objects` (its tag,
//! the operator's coarse position in the odometry frame, where its tag sits on it, whether it is
//! dynamic) and reproduces the node that wrote the log: the same estimator, its estimates of a
//! static object stood upright as the node stands them. `--coarse x,y,z` instead tracks the tag
//! `--tag-id` itself from a coarse position given in the base frame at the first odometry
//! message (every odometry pose is then re-expressed relative to that first one).
//!
//! Messages are taken in the order they reached the node (their MCAP log time; odometry before
//! a frame at the same time), stamped with their header time when present, else the log time.
//! Without camera poses in the log the camera sits on the mount (paper or release) on
//! `torso_link` with the waist joints at zero.
//!
//! Output: an MCAP with the estimate after every odometry message, as `foxglove.PoseInFrame` in
//! the `pelvis` frame on `/perception/object_estimate` and as JSON (`state`, `age_s`, position,
//! xyzw orientation) on `/perception/object_estimate/state`.

use crate::rig::torso_in_base_neutral;
use crate::sensor_log::{OBJECTS_SCHEMA, ObjectSpec, ObjectsRecord};
use anyhow::Context;
use nalgebra::Vector3;
use physhsi_perception::camera::{CameraMount, PinholeCamera};
use physhsi_perception::detect::{DetectorBackend, GrayImage, TagDetector};
use physhsi_perception::estimator::{
    CoarseToFineEstimator, EstimateState, EstimatorConfig, ObjectEstimate, ObjectMotion, stand_upright,
};
use physhsi_perception::odometry::OdometrySample;
use physhsi_perception::se3::{Pose, relative};
use physhsi_record::messages::{CameraCalibration, FrameTransform, Odometry, RawImage};
use physhsi_record::{JsonSchema, Mono8Image, PinholeIntrinsics, Recorder, RecordingReader, Time, topics};
use std::path::{Path, PathBuf};

/// Topic of the estimate records (JSON).
pub const STATE_TOPIC: &str = "/perception/object_estimate/state";
/// Frame the estimated pose is expressed in.
pub const BASE_FRAME: &str = "pelvis";

/// Options of `physhsi perception replay`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {
    /// The recorded log (MCAP). Its argument id is not `log`: that is the global `--log` filter
    /// of the `physhsi` command line, and sharing it made clap panic on every replay.
    #[arg(id = "recording", value_name = "LOG")]
    pub log: PathBuf,
    /// Where to write the estimates (default: `<log>.estimates.mcap`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Track this object of the log's `/perception/objects` as the node that wrote it did.
    #[arg(long, required_unless_present = "coarse", conflicts_with_all = ["coarse", "tag_id", "tag_size", "dynamic"])]
    pub object: Option<String>,
    /// Coarse tag position in the base frame at the first odometry message, "x,y,z" metres.
    #[arg(long, value_parser = parse_vec3)]
    pub coarse: Option<Vector3<f32>>,
    /// The tag's tag36h11 id (with `--coarse`).
    #[arg(long, default_value_t = 0)]
    pub tag_id: u32,
    /// Edge of the tag's black square (metres; with `--coarse`).
    #[arg(long, default_value_t = 0.15)]
    pub tag_size: f32,
    /// The object can be carried (masked within ε when out of view; with `--coarse`).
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

impl ReplayArgs {
    /// The arguments of `physhsi perception replay <log> <options…>`, every option not given at
    /// its command-line default; the error is clap's usage message.
    pub fn parse(log: &Path, options: &[&str]) -> Result<Self, clap::Error> {
        #[derive(clap::Parser)]
        struct Replay {
            #[command(flatten)]
            args: ReplayArgs,
        }
        let log = log.as_os_str().to_owned();
        let argv = ["replay".into(), log].into_iter().chain(options.iter().map(|o| o.into()));
        <Replay as clap::Parser>::try_parse_from(argv).map(|r| r.args)
    }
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

/// One input as the node took it.
enum Event {
    Odometry { stamp: f64, pose: Pose },
    Frame { stamp: f64, camera_in_base: Pose, image: Option<GrayImage> },
}

/// An input and when it reached the node.
struct Arrival {
    at: f64,
    event: Event,
}

fn stamp_of(header: Option<&physhsi_record::messages::Timestamp>, log_time: Time) -> f64 {
    header.map_or(log_time, Time::from_foxglove).as_secs_f64()
}

/// What a log holds for the replay.
struct Log {
    /// Odometry and frames in arrival order.
    arrivals: Vec<Arrival>,
    calibration: Option<PinholeCamera>,
    /// The first odometry pose (the frame `--coarse` is given in).
    first_odometry: Pose,
    /// The tracked objects of a sensor log (`None`: the log has no `/perception/objects`).
    objects: Option<Vec<ObjectSpec>>,
}

/// Reads the log's odometry and frames in arrival order; without camera poses in the log each
/// image is a frame taken from `mount_in_base`.
fn read_log(args: &ReplayArgs, mount_in_base: &Pose) -> anyhow::Result<Log> {
    let reader = RecordingReader::open(&args.log)
        .with_context(|| format!("cannot read the log {}", args.log.display()))?;
    let has = |topic: &str| reader.channels().iter().any(|c| c.topic == topic);
    let mut arrivals = Vec::new();
    let mut first: Option<Pose> = None;
    for m in reader.messages::<Odometry>(&args.odometry_topic)? {
        let m = m?;
        let sample = physhsi_record::OdometrySample::from_foxglove(&m.message)?;
        first.get_or_insert(sample.pose);
        let stamp = stamp_of(m.message.timestamp.as_ref(), m.log_time);
        arrivals.push(Arrival {
            at: m.log_time.as_secs_f64(),
            event: Event::Odometry { stamp, pose: sample.pose },
        });
    }
    let Some(first_odometry) = first else {
        anyhow::bail!(
            "{}: no odometry on `{}`; the estimator needs odometry",
            args.log.display(),
            args.odometry_topic
        );
    };
    let mut images = std::collections::BTreeMap::new();
    if has(&args.image_topic) {
        for m in reader.messages::<RawImage>(&args.image_topic)? {
            let m = m?;
            let image = Mono8Image::from_raw_image(&m.message)?;
            let stamp = m.message.timestamp.as_ref().map_or(m.log_time, Time::from_foxglove);
            images.insert(stamp, (m.log_time, GrayImage::new(image.width, image.height, image.pixels)?));
        }
    }
    if has(topics::CAMERA_POSE_IN_BASE) {
        for m in reader.messages::<FrameTransform>(topics::CAMERA_POSE_IN_BASE)? {
            let m = m?;
            let camera_in_base = physhsi_record::Transform::from_foxglove(&m.message)?.pose();
            let stamp = m.message.timestamp.as_ref().map_or(m.log_time, Time::from_foxglove);
            let image = images.remove(&stamp).map(|(_, image)| image);
            let event = Event::Frame { stamp: stamp.as_secs_f64(), camera_in_base, image };
            arrivals.push(Arrival { at: m.log_time.as_secs_f64(), event });
        }
        if let Some((stamp, _)) = images.first_key_value() {
            anyhow::bail!(
                "{}: the image stamped {} s on `{}` has no camera pose on `{}`",
                args.log.display(),
                stamp.as_secs_f64(),
                args.image_topic,
                topics::CAMERA_POSE_IN_BASE
            );
        }
    } else {
        for (stamp, (at, image)) in images {
            let event = Event::Frame {
                stamp: stamp.as_secs_f64(),
                camera_in_base: *mount_in_base,
                image: Some(image),
            };
            arrivals.push(Arrival { at: at.as_secs_f64(), event });
        }
    }
    // In arrival order, odometry before a frame that arrived at the same time (stable).
    arrivals.sort_by(|a, b| {
        a.at.total_cmp(&b.at)
            .then_with(|| matches!(a.event, Event::Frame { .. }).cmp(&matches!(b.event, Event::Frame { .. })))
    });
    let calibration = if has(&args.calibration_topic) {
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
    let objects = if has(topics::PERCEPTION_OBJECTS) {
        let mut all = Vec::new();
        for record in
            reader.json_messages::<ObjectsRecord>(topics::PERCEPTION_OBJECTS, Some(OBJECTS_SCHEMA))?
        {
            all.extend(record?.message.objects);
        }
        Some(all)
    } else {
        None
    };
    Ok(Log { arrivals, calibration, first_odometry, objects })
}

/// What the replay tracks, resolved from the arguments and the log.
struct Target {
    tag_id: u32,
    tag_size: f32,
    motion: ObjectMotion,
    /// The coarse position, in the frame the odometry poses are fed in.
    coarse: Vector3<f32>,
    /// The tag's pose on the object (identity: the tag itself is tracked).
    tag_in_object: Pose,
    /// Whether estimates are stood upright (a static object of a sensor log).
    upright: bool,
    /// The estimator's start time.
    start: f64,
    /// Every odometry pose is fed as `reframe⁻¹ · pose`.
    reframe: Pose,
}

fn target(args: &ReplayArgs, log: &Log) -> anyhow::Result<Target> {
    match (&args.object, args.coarse) {
        (Some(name), _) => {
            let Some(objects) = &log.objects else {
                anyhow::bail!(
                    "{}: --object {name}: the log has no `{}` (only a sensor log does); give --coarse instead",
                    args.log.display(),
                    topics::PERCEPTION_OBJECTS
                );
            };
            let Some(o) = objects.iter().find(|o| &o.name == name) else {
                let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
                anyhow::bail!("{}: --object {name}: the log tracks {names:?}", args.log.display())
            };
            let motion = if o.dynamic { ObjectMotion::Dynamic } else { ObjectMotion::Static };
            Ok(Target {
                tag_id: o.tag_id,
                tag_size: o.tag_size_m,
                motion,
                coarse: Vector3::from(o.coarse_in_odometry),
                tag_in_object: o.tag_in_object(),
                upright: !o.dynamic,
                start: o.start_s,
                reframe: Pose::identity(),
            })
        }
        (None, Some(coarse)) => {
            let first_stamp = log.arrivals.iter().map(|a| match a.event {
                Event::Odometry { stamp, .. } | Event::Frame { stamp, .. } => stamp,
            });
            let start = first_stamp.fold(f64::INFINITY, f64::min);
            Ok(Target {
                tag_id: args.tag_id,
                tag_size: args.tag_size,
                motion: if args.dynamic { ObjectMotion::Dynamic } else { ObjectMotion::Static },
                coarse,
                tag_in_object: Pose::identity(),
                upright: false,
                start: if start.is_finite() { start } else { 0.0 },
                reframe: log.first_odometry,
            })
        }
        (None, None) => anyhow::bail!("perception replay: give --object <name> or --coarse x,y,z"),
    }
}

/// The default output path: `<log>.estimates.mcap` next to the log.
pub fn default_output(log: &Path) -> PathBuf {
    log.with_extension("estimates.mcap")
}

/// Runs the replay and returns the estimates written (stamp, estimate).
pub fn replay(args: &ReplayArgs) -> anyhow::Result<Vec<(f64, ObjectEstimate)>> {
    let mount = if args.official { CameraMount::release() } else { CameraMount::paper() };
    let log = read_log(args, &mount.camera_in_base(&torso_in_base_neutral()))?;
    let target = target(args, &log)?;
    let camera = log.calibration.unwrap_or_else(PinholeCamera::d455);
    let config = if args.official {
        EstimatorConfig::release(target.motion, target.tag_in_object)
    } else {
        EstimatorConfig::paper(target.motion, target.tag_in_object)
    };
    let mut estimator = CoarseToFineEstimator::new(config, target.coarse, target.start)?;
    let mut detector = TagDetector::new(DetectorBackend::Kornia, camera, target.tag_size)?;
    let out = args.out.clone().unwrap_or_else(|| default_output(&args.log));
    let mut rec = Recorder::create(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let schema = JsonSchema::new("physhsi.ObjectEstimate", RECORD_SCHEMA)?;
    let mut written = Vec::new();
    for arrival in log.arrivals {
        match arrival.event {
            Event::Frame { stamp, camera_in_base, image } => {
                let found = match image {
                    Some(image) => detector.detect(&image)?.into_iter().find(|d| d.id == target.tag_id),
                    None => None,
                };
                estimator.push_frame(stamp, &camera_in_base, found.as_ref().map(|d| &d.tag_in_camera))?;
            }
            Event::Odometry { stamp, pose } => {
                let base = relative(&target.reframe, &pose);
                estimator.push_odometry(OdometrySample::new(stamp, base)?)?;
                let mut e = estimator.estimate(stamp)?;
                if target.upright && e.state != EstimateState::Masked {
                    e.pose = base.inverse() * stand_upright(&(base * e.pose), &target.tag_in_object);
                }
                let time = Time::from_secs_f64(stamp)?;
                rec.pose(topics::OBJECT_ESTIMATE, time, BASE_FRAME, &e.pose)?;
                let record = EstimateRecord {
                    stamp_s: stamp,
                    state: e.state.name().to_owned(),
                    age_s: e.age,
                    position_m: e.pose.translation.vector.into(),
                    orientation_xyzw: physhsi_math::quat_to_xyzw(&e.pose.rotation),
                };
                rec.log_json(STATE_TOPIC, time, &schema, &record)?;
                written.push((stamp, e));
            }
        }
    }
    rec.finish()?;
    Ok(written)
}
