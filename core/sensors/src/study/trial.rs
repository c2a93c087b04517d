//! One scripted approach: a robot walks from ≥ 5 m towards a box using only the coarse-to-fine
//! estimate, with simulated drifting odometry and rendered head-camera frames.

use super::StudyConfig;
use crate::odometry::DriftingOdometry;
use crate::render::Renderer;
use crate::rig::{HeadCamera, torso_in_base_neutral};
use crate::scene::{Scene, SceneBox, TagPlacement};
use nalgebra::{UnitQuaternion, Vector3};
use physhsi_perception::detect::{DetectorBackend, TagDetector};
use physhsi_perception::estimator::{CoarseToFineEstimator, EstimateState, EstimatorConfig, ObjectMotion};
use physhsi_perception::se3::{pose_from, position_error, relative};
use physhsi_perception::tag::TagLayout;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f32::consts::PI;

/// One logged instant of a trial (every `log_every` simulation steps).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StudySample {
    /// Trial index.
    pub trial: usize,
    /// Time since the start (seconds).
    pub t: f64,
    /// True horizontal distance from the base to the object centre (metres).
    pub distance_m: f32,
    /// The estimator's state.
    pub state: &'static str,
    /// Error of the estimated object position in the base frame (metres; NaN when masked).
    pub error_m: f32,
}

/// The outcome of one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialResult {
    /// Logged samples, in time order.
    pub samples: Vec<StudySample>,
    /// True distance when the estimate first became fine (`None`: the tag was never acquired).
    pub switch_distance_m: Option<f32>,
    /// Camera frames that were rendered and run through the detector.
    pub frames_rendered: usize,
    /// Whether the robot reached the stop distance before the timeout.
    pub reached: bool,
}

/// The study's object: a box on the ground with a tag on its +x face.
const BOX_HALF: [f32; 3] = [0.2, 0.2, 0.2];
/// Tag id used on the box.
const TAG_ID: u32 = 7;
/// Nominal pelvis height while walking (metres).
const PELVIS_HEIGHT: f32 = 0.75;

/// Runs trial `index` of the study.
pub fn run_trial(config: &StudyConfig, index: usize) -> anyhow::Result<TrialResult> {
    let stream = |k: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        rng.set_stream(4 * index as u64 + k);
        rng
    };
    let mut rng = stream(0);
    let mut noise_rng = stream(2);

    // The object, facing roughly the robot's start.
    let bearing = rng.random_range(0.0..2.0 * PI);
    let start_distance = rng.random_range(config.start_distance_m.0..config.start_distance_m.1);
    let half = Vector3::from(BOX_HALF);
    let face_yaw = bearing + rng.random_range(-config.face_yaw_deg..config.face_yaw_deg).to_radians();
    let object = pose_from(
        Vector3::new(0.0, 0.0, half.z),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), face_yaw),
    );
    let tag = TagLayout::new(TAG_ID, config.tag_size_m)?;
    let tag_in_object = SceneBox::front_face_tag(&half);
    let scene =
        Scene::tagged_box_on_ground(200, 90, object, half, TagPlacement { tag, tag_in_box: tag_in_object })
            .validated()?;
    let tag_in_world = object * tag_in_object;

    // The robot's start, facing the coarse estimate (with a small heading error).
    let start_xy = Vector3::new(bearing.cos(), bearing.sin(), 0.0) * start_distance;
    let offset_dir = rng.random_range(0.0..2.0 * PI);
    let offset_len = rng.random_range(config.coarse_offset_m.0..config.coarse_offset_m.1);
    let offset_world = Vector3::new(offset_dir.cos(), offset_dir.sin(), 0.0) * offset_len;
    let coarse_world = object.translation.vector + offset_world;
    let to_coarse = coarse_world - start_xy;
    let mut heading = to_coarse.y.atan2(to_coarse.x)
        + rng.random_range(-config.heading_error_deg..config.heading_error_deg).to_radians();
    let mut xy = start_xy.xy();
    let body = |xy: nalgebra::Vector2<f32>, heading: f32, t: f32| {
        let gait = 2.0 * PI * config.gait_hz * t;
        let sway = UnitQuaternion::from_euler_angles(
            1.5f32.to_radians() * (0.5 * gait).sin(),
            1.0f32.to_radians() * gait.sin(),
            0.0,
        );
        pose_from(
            Vector3::new(xy.x, xy.y, PELVIS_HEIGHT + 0.01 * gait.sin()),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading) * sway,
        )
    };
    let base_0 = body(xy, heading, 0.0);
    let coarse_in_base_0 = base_0.inverse_transform_point(&coarse_world.into()).coords;

    let mut estimator = CoarseToFineEstimator::new(
        EstimatorConfig {
            grasp_distance: config.grasp_distance_m,
            ..EstimatorConfig::paper(ObjectMotion::Dynamic, tag_in_object)
        },
        coarse_in_base_0,
        0.0,
    )?;
    let mut odometry = DriftingOdometry::new(config.odometry, &base_0, 0.0, stream(1))?;
    let head = HeadCamera { model: config.camera, mount: config.mount };
    let renderer = Renderer::new(config.camera, config.render)?;
    let mut detector = TagDetector::new(DetectorBackend::Kornia, config.camera, config.tag_size_m)?;
    let camera_in_base = head.camera_in_base(&torso_in_base_neutral());

    let mut result =
        TrialResult { samples: Vec::new(), switch_distance_m: None, frames_rendered: 0, reached: false };
    let frame_period = 1.0 / config.camera_hz;
    let mut next_frame = 0.0;
    let steps = (config.timeout_s / config.dt_s).ceil() as usize;
    for step in 0..=steps {
        let t = step as f64 * config.dt_s;
        let base = body(xy, heading, t as f32);
        for sample in odometry.step(t, &base)? {
            estimator.push_odometry(sample)?;
        }
        if t + 1e-9 >= next_frame {
            next_frame += frame_period;
            let camera_world = base * camera_in_base;
            let detection = if head.frames_whole_tag(&camera_world, &tag, &tag_in_world) {
                result.frames_rendered += 1;
                let image = renderer.render(&scene, &camera_world, &mut noise_rng)?;
                detector.detect(&image)?.into_iter().find(|d| d.id == TAG_ID)
            } else {
                None
            };
            estimator.push_frame(t, &camera_in_base, detection.as_ref().map(|d| &d.tag_in_camera))?;
        }
        if !estimator.has_odometry() {
            // The first odometry sample is still in flight (latency): stand still.
            continue;
        }
        let estimate = estimator.estimate(t)?;
        let truth = relative(&base, &object);
        let distance = (object.translation.vector.xy() - xy).norm();
        if estimate.state == EstimateState::Fine && result.switch_distance_m.is_none() {
            result.switch_distance_m = Some(distance);
        }
        if step % config.log_every == 0 {
            result.samples.push(StudySample {
                trial: index,
                t,
                distance_m: distance,
                state: estimate.state.name(),
                error_m: match estimate.state {
                    EstimateState::Masked => f32::NAN,
                    _ => position_error(&estimate.pose, &truth),
                },
            });
        }
        // Walk towards the estimate; stop once it is within the stop distance.
        if estimate.state == EstimateState::Masked {
            result.reached = true;
            break;
        }
        let target = estimate.pose.translation.vector.xy();
        if target.norm() < config.stop_distance_m {
            result.reached = true;
            break;
        }
        let bearing_err = target.y.atan2(target.x);
        let yaw_rate = (2.0 * bearing_err).clamp(-config.max_yaw_rate, config.max_yaw_rate);
        let speed = if bearing_err.abs() < 1.0 { config.walk_speed_mps } else { 0.1 };
        heading += yaw_rate * config.dt_s as f32;
        xy += nalgebra::Vector2::new(heading.cos(), heading.sin()) * speed * config.dt_s as f32;
    }
    Ok(result)
}
