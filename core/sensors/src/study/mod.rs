//! The localization study of paper §VI-B, reproduced in simulation.
//!
//! Each trial places a 0.4 m box with a tag36h11 tag on one face on the ground, starts the robot
//! 5–6 m away facing the user's coarse estimate (off by ≈ 0.3 m), and walks it towards the
//! estimate at 0.5 m/s with the coarse-to-fine estimator in the loop: drifting odometry
//! ([`crate::odometry`]), head-camera frames rendered by [`crate::render`] and detected by the
//! kornia backend. The trial ends when the estimate is within the stop distance (or masked) or
//! at the timeout. The report gives the paper's quantities: localization error against
//! robot–object distance for coarse and fine estimates, the coarse-to-fine switch distances and
//! the fraction of trials in which the tag was acquired (paper: ≈ 0.35 m, ≈ 0.05 m, ≈ 2.4 m,
//! 15/17).

mod output;
mod trial;

pub use output::{write_csv, write_plot};
pub use trial::{StudySample, TrialResult, run_trial};

use crate::odometry::OdometryNoise;
use crate::render::RenderOptions;
use physhsi_perception::camera::{CameraMount, PinholeCamera};
use physhsi_perception::estimator::{GRASP_DISTANCE_PAPER, GRASP_DISTANCE_RELEASE};
use rayon::prelude::*;

/// Everything that defines a study run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyConfig {
    /// Number of trials.
    pub trials: usize,
    /// Run seed; trial `i` uses streams derived from (seed, i).
    pub seed: u64,
    /// Range of the start distance (metres).
    pub start_distance_m: (f32, f32),
    /// Range of the coarse position's horizontal error (metres).
    pub coarse_offset_m: (f32, f32),
    /// Maximum angle between the tagged face's normal and the direction to the start (degrees).
    pub face_yaw_deg: f32,
    /// Maximum initial heading error relative to the coarse estimate (degrees).
    pub heading_error_deg: f32,
    /// Edge of the tag's black square (metres).
    pub tag_size_m: f32,
    /// Head camera model.
    pub camera: PinholeCamera,
    /// Head camera mount.
    pub mount: CameraMount,
    /// Renderer settings.
    pub render: RenderOptions,
    /// Odometry model.
    pub odometry: OdometryNoise,
    /// Grasp distance ε (metres).
    pub grasp_distance_m: f32,
    /// The robot stops when the estimated horizontal distance is below this (metres).
    pub stop_distance_m: f32,
    /// Walking speed (m/s).
    pub walk_speed_mps: f32,
    /// Maximum turning rate (rad/s).
    pub max_yaw_rate: f32,
    /// Step frequency of the body sway (Hz).
    pub gait_hz: f32,
    /// Simulation step (seconds).
    pub dt_s: f64,
    /// Camera frame rate (Hz).
    pub camera_hz: f64,
    /// Log a sample every this many steps.
    pub log_every: usize,
    /// Trial timeout (seconds).
    pub timeout_s: f64,
}

impl StudyConfig {
    /// The paper's setting: 50 trials, D455 86° × 57° at 640×480 on the paper's 40° bracket,
    /// ε = 0.6 m, a 0.15 m tag, 10 Hz camera, the default odometry assumption.
    pub fn paper() -> Self {
        Self {
            trials: 50,
            seed: 0,
            start_distance_m: (5.0, 6.0),
            coarse_offset_m: (0.25, 0.35),
            face_yaw_deg: 30.0,
            heading_error_deg: 10.0,
            tag_size_m: 0.15,
            camera: PinholeCamera::d455(),
            mount: CameraMount::paper(),
            render: RenderOptions::default(),
            odometry: OdometryNoise::default(),
            grasp_distance_m: GRASP_DISTANCE_PAPER,
            stop_distance_m: 0.7,
            walk_speed_mps: 0.5,
            max_yaw_rate: 0.8,
            gait_hz: 1.8,
            dt_s: 0.02,
            camera_hz: 10.0,
            log_every: 5,
            timeout_s: 30.0,
        }
    }

    /// The release's values where they differ: the 49.3° mount and ε = 0.65 m.
    pub fn official() -> Self {
        Self { mount: CameraMount::release(), grasp_distance_m: GRASP_DISTANCE_RELEASE, ..Self::paper() }
    }
}

/// The study's headline numbers (the keys of `--json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StudySummary {
    /// Median position error while coarse (metres).
    pub coarse_error_m_median: f32,
    /// Median position error while fine or propagated within 2 m of the object (metres).
    pub fine_error_m_median_within_2m: f32,
    /// Median true distance at the coarse-to-fine switch (metres).
    pub switch_distance_m_median: f32,
    /// Fraction of trials in which the tag was detected at least once.
    pub acquired_fraction: f32,
    /// Number of trials.
    pub trials: usize,
    /// Trials that reached the stop distance before the timeout.
    pub reached: usize,
    /// Camera frames rendered and run through the detector.
    pub frames_rendered: usize,
}

/// Runs every trial (in parallel; results do not depend on the thread count) and reports
/// progress on stderr through `progress` (called once per finished trial).
pub fn run_study(config: &StudyConfig, progress: &(dyn Fn() + Sync)) -> anyhow::Result<Vec<TrialResult>> {
    if config.trials == 0 {
        anyhow::bail!("study trials = 0: expected at least 1 trial");
    }
    (0..config.trials)
        .into_par_iter()
        .map(|i| {
            let r = run_trial(config, i);
            progress();
            r
        })
        .collect()
}

/// Median of the finite values (NaN when there are none).
pub fn median(values: &[f32]) -> f32 {
    let mut finite: Vec<f32> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return f32::NAN;
    }
    finite.sort_by(f32::total_cmp);
    let n = finite.len();
    if n % 2 == 1 { finite[n / 2] } else { 0.5 * (finite[n / 2 - 1] + finite[n / 2]) }
}

/// Computes the headline numbers from the trials.
pub fn summarize(results: &[TrialResult]) -> StudySummary {
    let samples = results.iter().flat_map(|r| r.samples.iter());
    let coarse: Vec<f32> = samples.clone().filter(|s| s.state == "coarse").map(|s| s.error_m).collect();
    let fine: Vec<f32> = samples
        .filter(|s| (s.state == "fine" || s.state == "propagated") && s.distance_m < 2.0)
        .map(|s| s.error_m)
        .collect();
    let switches: Vec<f32> = results.iter().filter_map(|r| r.switch_distance_m).collect();
    let acquired = switches.len();
    StudySummary {
        coarse_error_m_median: median(&coarse),
        fine_error_m_median_within_2m: median(&fine),
        switch_distance_m_median: median(&switches),
        acquired_fraction: acquired as f32 / results.len().max(1) as f32,
        trials: results.len(),
        reached: results.iter().filter(|r| r.reached).count(),
        frames_rendered: results.iter().map(|r| r.frames_rendered).sum(),
    }
}
