//! The simulated robot's onboard sensors for a rehearsal with perception in the loop: drifting
//! LiDAR odometry of the pelvis and head-camera frames rendered with the scene objects'
//! AprilTags, fed to a [`PerceptionNode`] as a G1's FAST-LIO and D455 feed it.
//!
//! What the camera sees: the ground and every scene object as a grey block. A fixed platform
//! (a chair's seat, a bed) is drawn down to the ground (its legs and frame), with its tag upright
//! in the middle of its front face (+x, the side a sitter's legs hang over); a dynamic box
//! carries its tag on its top face, as the release's box does. The operator's coarse position of
//! each tracked object is its true centre in the odometry's start frame moved horizontally by
//! `deploy.perception.coarse_offset_m` in a random direction. Frames are rendered only when a
//! tracked tag faces the camera and can lie wholly inside the image (otherwise no detection is
//! possible, and the frame is fed as one without a detection).
//!
//! Rendering and detecting a frame takes tens of milliseconds, so it runs on a camera thread,
//! as on the robot, and never holds up the physics a rehearsal serves in real time. The thread
//! renders and detects on one core only (the one worker of its own rayon pool): on the default
//! pool, over all cores, it starved the simulated robot and the runtime of a 2-core machine, and
//! the runtime saw stale states (BENCHMARKS.md "perception in the loop"). A frame taken at `t`
//! reaches the node at `t + 1 / camera_hz` of simulated time (the estimator anchors it at `t`
//! through the odometry). The node waits for the camera thread only if it is later than that,
//! so the results are the same whatever the threads' speed.
//!
//! With [`SimSensors::record_inputs`] every episode's inputs to the node (odometry samples,
//! frames with their camera poses and rendered images, the tracked objects) go to a sensor log
//! (`physhsi_sensors::sensor_log`), `perception_<episode>.mcap`, which `physhsi perception
//! replay --object <name>` re-runs to the same estimates.

use super::config::PerceptionConfig;
use super::perception_node::{PerceptionNode, TrackedObject};
use super::robot::Localization;
use crate::task::{ObjectSnapshot, Pose, Snapshot};
use nalgebra::{Isometry3, Vector3};
use physhsi_math::Vec3;
use physhsi_perception::camera::{CameraMount, PinholeCamera};
use physhsi_perception::detect::{DetectorBackend, GrayImage, TagDetection, TagDetector};
use physhsi_perception::estimator::{GRASP_DISTANCE_PAPER, ObjectMotion};
use physhsi_perception::tag::TagLayout;
use physhsi_sensors::odometry::{DriftingOdometry, OdometryNoise};
use physhsi_sensors::render::{RenderOptions, Renderer};
use physhsi_sensors::rig::HeadCamera;
use physhsi_sensors::scene::{Scene, SceneBox, ScenePlane, TagPlacement};
use physhsi_sensors::sensor_log::{ObjectSpec, SensorLogWriter};
use physhsi_sim::{ObjectId, World};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender};
use std::time::Duration;

/// Grey level of the background and of the objects' blocks.
const BACKGROUND: u8 = 200;
const OBJECT_SHADE: u8 = 90;

/// The simulated odometry and head camera, and the perception node they feed.
pub struct SimSensors {
    cfg: PerceptionConfig,
    head: HeadCamera,
    camera: CameraThread,
    rng: ChaCha8Rng,
    episode: Option<SensorEpisode>,
    /// Where each episode's sensor log goes, and how many episodes have started.
    recording: Option<PathBuf>,
    episodes: u64,
}

/// One episode's sensors: the odometry started at the episode's start pose, the scene as
/// rendered, the frames on their way to the node, and the node with this episode's coarse
/// positions.
struct SensorEpisode {
    odometry: DriftingOdometry,
    node: PerceptionNode,
    scene: Arc<Scene>,
    tags: Vec<(TagLayout, Isometry3<f32>)>,
    pending: VecDeque<Frame>,
    t: f64,
    next_frame: f64,
    rendered: u64,
    /// The tracked objects as a sensor log describes them.
    specs: Vec<ObjectSpec>,
    log: Option<SensorLogWriter>,
}

/// A frame taken, not yet given to the node.
struct Frame {
    stamp: f64,
    camera_in_base: Pose,
    /// Whether the camera thread has it (otherwise no tag could be in view).
    rendered: bool,
}

/// A frame for the camera thread: the scene, where the camera is, the seed of its image noise.
struct Job {
    scene: Arc<Scene>,
    camera_in_world: Isometry3<f32>,
    seed: u64,
    /// Send the image back with the detections (for the sensor log).
    keep_image: bool,
}

/// What the camera thread returns for a frame.
type Seen = (Vec<TagDetection>, Option<GrayImage>);

/// The thread that renders and detects frames, in the order they were sent: the one worker of
/// its own rayon pool, so the renderer's and the detector's parallel loops stay on that core.
struct CameraThread {
    jobs: Sender<Job>,
    results: Receiver<anyhow::Result<Seen>>,
    /// Kept alive for the worker; dropped after `jobs`, whose end stops the worker's loop.
    _pool: rayon::ThreadPool,
}

impl CameraThread {
    /// Starts the thread; the renderer and the detector are made on it (they never cross
    /// threads), and an error making them is returned here.
    fn spawn(camera: PinholeCamera, tag_size: f32, supersampling: u32) -> anyhow::Result<Self> {
        let (jobs, inbox) = std::sync::mpsc::channel::<Job>();
        let (outbox, results) = std::sync::mpsc::channel();
        let (ready_tx, ready) = std::sync::mpsc::channel::<anyhow::Result<()>>();
        // A panic ends the worker: its channels close and the next receive reports it.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .thread_name(|_| "physhsi-sim-camera".into())
            .panic_handler(|_| tracing::error!("the simulated robot's camera thread panicked"))
            .build()?;
        pool.spawn(move || {
            let made = Renderer::new(camera, RenderOptions { supersampling, ..RenderOptions::default() })
                .and_then(|r| Ok((r, TagDetector::new(DetectorBackend::Kornia, camera, tag_size)?)));
            let (renderer, mut detector) = match made {
                Ok(made) => {
                    let _ = ready_tx.send(Ok(()));
                    made
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e.into()));
                    return;
                }
            };
            for job in inbox {
                let mut rng = ChaCha8Rng::seed_from_u64(job.seed);
                let detections = renderer
                    .render(&job.scene, &job.camera_in_world, &mut rng)
                    .and_then(|image| Ok((detector.detect(&image)?, job.keep_image.then_some(image))))
                    .map_err(anyhow::Error::from);
                if outbox.send(detections).is_err() {
                    break;
                }
            }
        });
        ready
            .recv()
            .map_err(|_| anyhow::anyhow!("the simulated robot's camera thread stopped at its start"))??;
        Ok(Self { jobs, results, _pool: pool })
    }

    fn send(&self, job: Job) -> anyhow::Result<()> {
        self.jobs.send(job).map_err(|_| anyhow::anyhow!("the simulated robot's camera thread stopped"))
    }

    /// The detections (and the image, if asked for) of the oldest frame sent and not yet
    /// received (waits for them).
    fn receive(&self) -> anyhow::Result<Seen> {
        self.results.recv().map_err(|_| anyhow::anyhow!("the simulated robot's camera thread stopped"))?
    }
}

impl SimSensors {
    /// Sensors with `cfg` (the D455 on the paper's bracket), their noise from `seed`.
    pub fn new(cfg: &PerceptionConfig, seed: u64) -> anyhow::Result<Self> {
        let camera = PinholeCamera::d455();
        Ok(Self {
            cfg: cfg.clone(),
            head: HeadCamera { model: camera, mount: CameraMount::paper() },
            camera: CameraThread::spawn(camera, cfg.tag_size_m, cfg.supersampling)?,
            rng: ChaCha8Rng::seed_from_u64(seed),
            episode: None,
            recording: None,
            episodes: 0,
        })
    }

    /// Writes every episode's inputs from now on to `dir/perception_<episode>.mcap` (the episode
    /// under way included, if nothing has reached its node yet).
    pub fn record_inputs(&mut self, dir: PathBuf) -> anyhow::Result<()> {
        std::fs::create_dir_all(&dir)
            .map_err(|e| anyhow::anyhow!("cannot create the sensor-log folder {}: {e}", dir.display()))?;
        self.recording = Some(dir);
        let untouched = self.episode.as_ref().is_some_and(|ep| ep.t == 0.0 && ep.log.is_none());
        if untouched {
            let log = self.open_log()?;
            if let Some(ep) = self.episode.as_mut() {
                ep.log = log;
            }
        }
        Ok(())
    }

    /// The current episode's sensor log, if recording.
    fn open_log(&self) -> anyhow::Result<Option<SensorLogWriter>> {
        let (Some(dir), Some(ep)) = (&self.recording, &self.episode) else { return Ok(None) };
        let path = dir.join(format!("perception_{:03}.mcap", self.episodes));
        Ok(Some(SensorLogWriter::create(&path, &self.head.model, ep.specs.clone())?))
    }

    /// Closes the current episode's sensor log (an episode's log is closed when the next one
    /// starts; call this after the last).
    pub fn finish_recording(&mut self) -> anyhow::Result<()> {
        match self.episode.as_mut().and_then(|ep| ep.log.take()) {
            Some(log) => log.finish(),
            None => Ok(()),
        }
    }

    /// Starts an episode at the state `s` of `world`: the odometry's start frame is the pelvis
    /// now, and the objects named `tracked` get tags and coarse positions.
    pub fn start(&mut self, world: &World, s: &Snapshot, tracked: &[String]) -> anyhow::Result<()> {
        // The last episode's frames still on the camera thread are dropped.
        self.finish_recording()?;
        if let Some(ep) = self.episode.take() {
            for _ in ep.pending.iter().filter(|f| f.rendered) {
                self.camera.receive()?;
            }
        }
        self.episodes += 1;
        let start = Pose::new(s.base.pos, s.base.rot).to_isometry();
        let mut boxes = Vec::new();
        let mut objects = Vec::new();
        for (k, o) in s.objects.iter().enumerate().filter(|(_, o)| o.enabled) {
            let dynamic = world.object_is_dynamic(ObjectId(k))?;
            let (mut scene_box, tag_in_block) = appearance(o, dynamic);
            if tracked.contains(&o.name) {
                let tag = TagLayout::new(objects.len() as u32 + 1, self.cfg.tag_size_m)?;
                scene_box.tags.push(TagPlacement { tag, tag_in_box: tag_in_block });
                let object = o.pose.to_isometry();
                let offset = self.coarse_offset();
                objects.push(TrackedObject {
                    name: o.name.clone(),
                    half_extents: o.half_extents,
                    tag_id: tag.id,
                    tag_in_object: Pose::from_isometry(&(object.inverse() * scene_box.pose * tag_in_block)),
                    motion: if dynamic { ObjectMotion::Dynamic } else { ObjectMotion::Static },
                    coarse_in_start: start
                        .inverse_transform_point(&(object.translation.vector + offset).into())
                        .coords,
                });
            }
            boxes.push(scene_box);
        }
        let scene =
            Scene { background: BACKGROUND, planes: vec![ScenePlane::ground()], boxes }.validated()?;
        let tags = scene.boxes.iter().flat_map(|b| b.tag_poses().collect::<Vec<_>>()).collect();
        let specs = objects.iter().map(|o| spec_of(o, self.cfg.tag_size_m)).collect();
        let node = PerceptionNode::new(GRASP_DISTANCE_PAPER, objects, 0.0)?;
        let noise = OdometryNoise {
            rate_hz: self.cfg.odometry_hz as f64,
            latency_s: self.cfg.odometry_latency_s as f64,
            position_walk: self.cfg.odometry_position_walk,
            vertical_walk: 0.5 * self.cfg.odometry_position_walk,
            yaw_walk: self.cfg.odometry_yaw_walk_deg.to_radians(),
        };
        let odometry = DriftingOdometry::new(noise, &start, 0.0, ChaCha8Rng::from_rng(&mut self.rng))?;
        self.episode = Some(SensorEpisode {
            odometry,
            node,
            scene: Arc::new(scene),
            tags,
            pending: VecDeque::new(),
            t: 0.0,
            next_frame: 0.0,
            rendered: 0,
            specs,
            log: None,
        });
        let log = self.open_log()?;
        if let Some(ep) = self.episode.as_mut() {
            ep.log = log;
        }
        Ok(())
    }

    fn coarse_offset(&mut self) -> Vec3 {
        let [lo, hi] = self.cfg.coarse_offset_m;
        let length = if hi > lo { self.rng.random_range(lo..hi) } else { lo };
        let direction = self.rng.random_range(0.0..std::f32::consts::TAU);
        Vec3::new(direction.cos(), direction.sin(), 0.0) * length
    }

    /// Advances the sensors by `dt` seconds to the robot's pelvis at `pelvis` and its torso at
    /// `torso` (world poses): odometry, the frames whose processing time is over to the node,
    /// and a camera frame when one is due. A non-finite pose (a blow-up the simulated robot is
    /// about to reset) is skipped.
    pub fn step(&mut self, dt: f64, pelvis: &Pose, torso: &Pose) -> anyhow::Result<()> {
        let Some(ep) = self.episode.as_mut() else { return Ok(()) };
        if !pelvis.pos.iter().chain(torso.pos.iter()).all(|v| v.is_finite()) {
            return Ok(());
        }
        let base = pelvis.to_isometry();
        ep.t += dt;
        for sample in ep.odometry.step(ep.t, &base)? {
            ep.node.push_odometry(sample)?;
            if let Some(log) = ep.log.as_mut() {
                log.odometry(ep.t, &sample)?;
            }
        }
        let period = 1.0 / self.cfg.camera_hz as f64;
        while ep.pending.front().is_some_and(|f| f.stamp + period <= ep.t + 1e-9) {
            let frame = ep.pending.pop_front().expect("checked above");
            let (detections, image) =
                if frame.rendered { self.camera.receive()? } else { (Vec::new(), None) };
            ep.node.push_frame(frame.stamp, &frame.camera_in_base, &detections)?;
            if let Some(log) = ep.log.as_mut() {
                log.frame(ep.t, frame.stamp, &frame.camera_in_base.to_isometry(), image.as_ref())?;
            }
        }
        if ep.t + 1e-9 < ep.next_frame {
            return Ok(());
        }
        ep.next_frame += period;
        let torso_in_base = base.inverse() * torso.to_isometry();
        let camera_in_base = self.head.camera_in_base(&torso_in_base);
        let camera_in_world = base * camera_in_base;
        let rendered = ep.tags.iter().any(|(tag, at)| self.head.frames_whole_tag(&camera_in_world, tag, at));
        if rendered {
            ep.rendered += 1;
            let keep_image = ep.log.is_some();
            self.camera.send(Job {
                scene: ep.scene.clone(),
                camera_in_world,
                seed: self.rng.next_u64(),
                keep_image,
            })?;
        }
        ep.pending.push_back(Frame {
            stamp: ep.t,
            camera_in_base: Pose::from_isometry(&camera_in_base),
            rendered,
        });
        Ok(())
    }

    /// The node's localization now, stamped as received at `received`; `None` before the
    /// first odometry sample of the episode.
    pub fn localization(&mut self, received: Duration) -> anyhow::Result<Option<Localization>> {
        match self.episode.as_mut() {
            Some(ep) => ep.node.localization(ep.t, received),
            None => Ok(None),
        }
    }

    /// This episode's camera frames, the frames rendered (a tag could be in view) and the
    /// detections of tracked objects.
    pub fn counts(&self) -> (u64, u64, u64) {
        self.episode.as_ref().map_or((0, 0, 0), |ep| {
            let (frames, detections) = ep.node.counts();
            (frames, ep.rendered, detections)
        })
    }
}

/// How a sensor log describes a tracked object.
fn spec_of(o: &TrackedObject, tag_size_m: f32) -> ObjectSpec {
    ObjectSpec {
        name: o.name.clone(),
        tag_id: o.tag_id,
        tag_size_m,
        dynamic: o.motion == ObjectMotion::Dynamic,
        coarse_in_odometry: o.coarse_in_start.into(),
        tag_position: o.tag_in_object.pos.into(),
        tag_orientation_xyzw: physhsi_math::quat_to_xyzw(&o.tag_in_object.rot),
        start_s: 0.0,
    }
}

/// An object's block as the camera sees it (no tags yet) and where its tag goes on the block: a
/// fixed platform reaches down to the ground and shows its tag on its front face, a dynamic box
/// is itself and shows its tag on top.
fn appearance(o: &ObjectSnapshot, dynamic: bool) -> (SceneBox, Isometry3<f32>) {
    let block = |pose, half_extents| SceneBox { pose, half_extents, shade: OBJECT_SHADE, tags: vec![] };
    let pose = o.pose.to_isometry();
    if dynamic {
        return (block(pose, o.half_extents), SceneBox::top_face_tag(&o.half_extents));
    }
    let top = o.pose.pos.z + o.half_extents.z;
    let half = Vector3::new(o.half_extents.x, o.half_extents.y, 0.5 * top.max(2.0 * o.half_extents.z));
    let centre = Vec3::new(o.pose.pos.x, o.pose.pos.y, top - half.z);
    let pose = Isometry3::from_parts(nalgebra::Translation3::from(centre), pose.rotation);
    (block(pose, half), SceneBox::front_face_tag(&half))
}
