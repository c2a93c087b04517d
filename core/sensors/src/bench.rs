//! `physhsi bench perception`: detection plus estimator update per 640×480 frame on one core,
//! the pure-Rust kornia backend against the AprilTag 3 C library on the same rendered images.
//!
//! Frames show a 0.15 m tag36h11 tag on a box face at 0.5–2.5 m, turned up to 50° away from the
//! camera, anywhere in the field of view, rendered with the default noise. Both backends run on
//! a one-thread rayon pool (the C library with one thread), interleaved frame by frame so that
//! the noisy shared VM slows both alike. The time of a frame is detection + pose + one
//! estimator update (`push_frame` + `estimate`). Pose error = distance between the estimated and
//! the true tag position in the camera frame.

use crate::render::{RenderOptions, Renderer};
use crate::scene::{Scene, SceneBox, TagPlacement};
use anyhow::Context;
use nalgebra::{UnitQuaternion, Vector3};
use physhsi_perception::camera::{PinholeCamera, link_to_optical};
use physhsi_perception::detect::{DetectorBackend, GrayImage, TagDetector};
use physhsi_perception::estimator::{CoarseToFineEstimator, EstimatorConfig, ObjectMotion};
use physhsi_perception::odometry::OdometrySample;
use physhsi_perception::se3::{Pose, pose_from, relative};
use physhsi_perception::tag::TagLayout;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Options of `physhsi bench perception`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Number of distinct rendered frames.
    #[arg(long, default_value_t = 60)]
    pub frames: usize,
    /// Passes over the frames (every frame is timed once per pass and backend).
    #[arg(long, default_value_t = 5)]
    pub passes: usize,
    /// Seed of the frame poses and the pixel noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// The benchmark's numbers (`--json` prints these keys).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BenchReport {
    /// Median time per frame of the production (kornia) path (ms).
    pub ms_median: f64,
    /// 99th percentile of the same (ms).
    pub ms_p99: f64,
    /// Median time per frame with the AprilTag C library (ms).
    pub c_lib_ms_median: f64,
    /// 99th percentile with the C library (ms).
    pub c_lib_ms_p99: f64,
    /// Speed of the production path relative to the C library (`c_lib_ms_median / ms_median`).
    pub speed_ratio_vs_c_lib: f64,
    /// Median tag position error of the production path (mm).
    pub pose_err_mm_median: f64,
    /// Median tag position error of the C library (mm).
    pub c_lib_pose_err_mm_median: f64,
    /// Frames in which the production path found the tag.
    pub detected: usize,
    /// Frames in which the C library found the tag.
    pub c_lib_detected: usize,
    /// Distinct frames.
    pub frames: usize,
}

impl std::fmt::Display for BenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "perception: detection + estimator update per 640×480 frame, 1 core")?;
        writeln!(
            f,
            "  kornia-apriltag : median {:.2} ms, p99 {:.2} ms, pose error median {:.1} mm, detected {}/{}",
            self.ms_median, self.ms_p99, self.pose_err_mm_median, self.detected, self.frames
        )?;
        writeln!(
            f,
            "  apriltag C 3.4.5: median {:.2} ms, p99 {:.2} ms, pose error median {:.1} mm, detected {}/{}",
            self.c_lib_ms_median,
            self.c_lib_ms_p99,
            self.c_lib_pose_err_mm_median,
            self.c_lib_detected,
            self.frames
        )?;
        write!(f, "  speed vs C: {:.2}× ({:.0} frames/s)", self.speed_ratio_vs_c_lib, 1000.0 / self.ms_median)
    }
}

/// One benchmark frame and the truth.
struct Frame {
    image: GrayImage,
    tag_in_camera: Pose,
}

const TAG_SIZE: f32 = 0.15;
const TAG_ID: u32 = 11;

fn make_frames(args: &BenchArgs, camera: &PinholeCamera) -> anyhow::Result<Vec<Frame>> {
    let renderer = Renderer::new(*camera, RenderOptions::default())?;
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let half = Vector3::new(0.15, 0.2, 0.2);
    let tag = TagLayout::new(TAG_ID, TAG_SIZE)?;
    let tag_in_box = SceneBox::front_face_tag(&half);
    let camera_world = pose_from(Vector3::new(0.0, 0.0, 1.0), link_to_optical());
    (0..args.frames)
        .map(|_| {
            let distance = rng.random_range(0.5f32..2.5);
            // Anywhere in the central 70 % of the field of view.
            let ax = rng.random_range(-0.35f32..0.35) * camera.hfov();
            let ay = rng.random_range(-0.35f32..0.35) * camera.vfov();
            let centre = Vector3::new(distance, -distance * ax.tan(), 1.0 - distance * ay.tan());
            // The tagged +x face turned towards the camera, then away by up to 50°.
            let facing = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::PI);
            let turn = UnitQuaternion::from_euler_angles(
                rng.random_range(-0.5f32..0.5),
                rng.random_range(-0.5f32..0.5),
                rng.random_range(-0.7f32..0.7),
            );
            let box_pose = pose_from(Vector3::zeros(), turn * facing);
            let box_pose =
                pose_from(centre - box_pose.rotation * tag_in_box.translation.vector, box_pose.rotation);
            let scene =
                Scene::tagged_box_on_ground(190, 100, box_pose, half, TagPlacement { tag, tag_in_box })
                    .validated()?;
            let image = renderer.render(&scene, &camera_world, &mut rng)?;
            Ok(Frame { image, tag_in_camera: relative(&camera_world, &(box_pose * tag_in_box)) })
        })
        .collect()
}

/// Times one backend on one frame: detection, then one estimator update. Returns the time (ms)
/// and the tag position error (mm) when the tag was found.
fn time_frame(
    detector: &mut TagDetector,
    estimator: &mut CoarseToFineEstimator,
    frame: &Frame,
    stamp: f64,
) -> anyhow::Result<(f64, Option<f64>)> {
    let t0 = Instant::now();
    let found = detector.detect(&frame.image)?.into_iter().find(|d| d.id == TAG_ID);
    estimator.push_odometry(OdometrySample::new(stamp, Pose::identity())?)?;
    estimator.push_frame(stamp, &Pose::identity(), found.as_ref().map(|d| &d.tag_in_camera))?;
    let estimate = estimator.estimate(stamp)?;
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    std::hint::black_box(estimate);
    let err = found.map(|d| {
        1e3 * (d.tag_in_camera.translation.vector - frame.tag_in_camera.translation.vector).norm() as f64
    });
    Ok((ms, err))
}

fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)]
}

/// Runs the benchmark.
pub fn run(args: &BenchArgs) -> anyhow::Result<BenchReport> {
    if args.frames == 0 || args.passes == 0 {
        anyhow::bail!("bench perception: --frames and --passes must be at least 1");
    }
    let camera = PinholeCamera::d455();
    let frames = make_frames(args, &camera)?;
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(1).build().context("cannot build a one-thread pool")?;
    pool.install(|| {
        let mut rust = TagDetector::new(DetectorBackend::Kornia, camera, TAG_SIZE)?;
        let mut c = TagDetector::new(DetectorBackend::AprilTagC, camera, TAG_SIZE)?;
        let config = EstimatorConfig::paper(ObjectMotion::Static, Pose::identity());
        let mut est_rust = CoarseToFineEstimator::new(config, Vector3::zeros(), 0.0)?;
        let mut est_c = est_rust.clone();
        let (mut ms_r, mut ms_c, mut err_r, mut err_c) = (vec![], vec![], vec![], vec![]);
        let (mut det_r, mut det_c) = (0, 0);
        let mut stamp = 0.0;
        for pass in 0..args.passes {
            for frame in &frames {
                stamp += 0.01;
                let (tr, er) = time_frame(&mut rust, &mut est_rust, frame, stamp)?;
                let (tc, ec) = time_frame(&mut c, &mut est_c, frame, stamp)?;
                ms_r.push(tr);
                ms_c.push(tc);
                if pass == 0 {
                    det_r += usize::from(er.is_some());
                    det_c += usize::from(ec.is_some());
                    err_r.extend(er);
                    err_c.extend(ec);
                }
            }
        }
        let (m_r, m_c) = (percentile(&ms_r, 0.5), percentile(&ms_c, 0.5));
        Ok(BenchReport {
            ms_median: m_r,
            ms_p99: percentile(&ms_r, 0.99),
            c_lib_ms_median: m_c,
            c_lib_ms_p99: percentile(&ms_c, 0.99),
            speed_ratio_vs_c_lib: m_c / m_r,
            pose_err_mm_median: percentile(&err_r, 0.5),
            c_lib_pose_err_mm_median: percentile(&err_c, 0.5),
            detected: det_r,
            c_lib_detected: det_c,
            frames: frames.len(),
        })
    })
}
