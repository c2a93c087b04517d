//! `[deploy]`: the runtime's rates, start-up sequence and safety limits.
//!
//! None of these values is in the paper or the release (both leave deployment to the Unitree
//! SDK's examples); each default below says where it comes from.

use crate::config::{check_non_negative, check_positive};
use serde::{Deserialize, Serialize};

/// Runtime settings (`[deploy]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeployConfig {
    /// Policy rate (Hz). 50, the rate the policies are trained at (paper §IV, 0.02 s control step).
    pub control_hz: f32,
    /// Seconds of damping (kp = 0) after the first state arrives, before the soft start: the
    /// Unitree examples' "damping mode" start. 0.5 s.
    pub damping_s: f32,
    /// Velocity gain of damping mode (N·m·s/rad, every motor). 2.0, the G1's hip kd in the
    /// release's gain table.
    pub damping_kd: f32,
    /// Seconds over which the PD target moves linearly from the measured pose to the policy's
    /// default pose before the policy takes over. 2.0 s (the Unitree G1 examples move to their
    /// start pose over 2–3 s).
    pub soft_start_s: f32,
    /// Least time the runtime holds the default pose after the soft start before the policy
    /// starts (s). 0.0.
    pub hold_s: f32,
    /// After the hold, wait for the remote's start button (pressed once the robot is lowered
    /// from its gantry) before the policy runs. true (the Unitree examples start on a button).
    pub wait_for_start: bool,
    /// Longest a policy episode may run (s); 0 for no limit. 0.
    pub max_policy_s: f32,
    /// Safety limits.
    pub safety: SafetyConfig,
    /// Where the simulated robot's localization comes from.
    pub perception: PerceptionConfig,
}

/// Where the simulated robot's localization comes from (`[deploy.perception]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LocalizationSource {
    /// The simulator's true poses (perfect odometry, objects known exactly), passed through
    /// the task's training-time perception mask by the runtime.
    Truth,
    /// The perception chain in the loop: drifting odometry, head-camera frames rendered with
    /// the objects' AprilTags, the tag detector and the coarse-to-fine estimator.
    Camera,
}

/// The simulated robot's perception (`[deploy.perception]`): what it renders and how its
/// odometry drifts. The defaults are the localization study's (`physhsi perception study`,
/// `docs/perception.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerceptionConfig {
    /// `camera` (the chain in the loop) or `truth`. camera.
    pub source: LocalizationSource,
    /// Head-camera frames per second that are detected. 10, the study's rate.
    pub camera_hz: f32,
    /// Edge of each tag's black square (m). 0.15, the study's tag.
    pub tag_size_m: f32,
    /// Samples per pixel side of the rendered frames. 1: the study's 2 (four samples a pixel)
    /// made a frame ≈ 4× dearer, and over DDS the camera then starved the simulated robot and
    /// the runtime of this 2-core machine (BENCHMARKS.md "perception in the loop").
    pub supersampling: u32,
    /// Range of the horizontal error of the operator's coarse object position (m). [0.25,
    /// 0.35]: the paper's measured long-range error is 0.35 m (§VI-B).
    pub coarse_offset_m: [f32; 2],
    /// Odometry samples per second. 10, the Mid-360's scan rate.
    pub odometry_hz: f32,
    /// Odometry latency (s). 0.03.
    pub odometry_latency_s: f32,
    /// Horizontal odometry drift per axis (m/√s). 0.01 (an assumption, `docs/perception.md`).
    pub odometry_position_walk: f32,
    /// Yaw drift of the odometry (degrees/√s). 0.1 (an assumption).
    pub odometry_yaw_walk_deg: f32,
    /// Write each rehearsal episode's perception inputs (odometry, camera frames with their
    /// images, the tracked objects) to `<out>/perception/perception_<episode>.mcap`, which
    /// `physhsi perception replay --object <name>` re-runs (`physhsi robot sim` takes
    /// `--record-perception <dir>` instead). false: an image is 300 kB, about 20 MB per episode.
    pub record_inputs: bool,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        Self {
            source: LocalizationSource::Camera,
            camera_hz: 10.0,
            tag_size_m: 0.15,
            supersampling: 1,
            coarse_offset_m: [0.25, 0.35],
            odometry_hz: 10.0,
            odometry_latency_s: 0.03,
            odometry_position_walk: 0.01,
            odometry_yaw_walk_deg: 0.1,
            record_inputs: false,
        }
    }
}

impl PerceptionConfig {
    fn validate(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            !(self.record_inputs && self.source == LocalizationSource::Truth),
            "deploy.perception.record_inputs = true with source = \"truth\": the true localization has no sensor inputs to record; use source = \"camera\""
        );
        check_positive([
            ("deploy.perception.camera_hz", self.camera_hz),
            ("deploy.perception.tag_size_m", self.tag_size_m),
            ("deploy.perception.odometry_hz", self.odometry_hz),
        ])?;
        check_non_negative([
            ("deploy.perception.coarse_offset_m", self.coarse_offset_m[0]),
            ("deploy.perception.odometry_latency_s", self.odometry_latency_s),
            ("deploy.perception.odometry_position_walk", self.odometry_position_walk),
            ("deploy.perception.odometry_yaw_walk_deg", self.odometry_yaw_walk_deg),
        ])?;
        anyhow::ensure!(
            (1..=8).contains(&self.supersampling),
            "deploy.perception.supersampling = {}: expected 1 to 8 samples per pixel side",
            self.supersampling
        );
        anyhow::ensure!(
            self.coarse_offset_m[1].is_finite() && self.coarse_offset_m[1] >= self.coarse_offset_m[0],
            "deploy.perception.coarse_offset_m = {:?}: expected [low, high] with 0 <= low <= high",
            self.coarse_offset_m
        );
        Ok(())
    }
}

/// Safety triggers (`[deploy.safety]`): any one switches to damping within the tick it is seen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    /// A robot state older than this (ms) is stale. 50 ms: 2.5 policy ticks. One tick (20 ms)
    /// was measured too tight over dust_dds on a 2-vCPU machine: at 200 Hz on loopback,
    /// with nothing else running, states arrive up to 28 ms apart (99th percentile 10 ms);
    /// in a rehearsal, with the simulator beside the runtime, up to 96 ms (BENCHMARKS.md).
    pub max_state_age_ms: f32,
    /// Largest base tilt, the angle between the pelvis z axis and the vertical (rad). 1.0
    /// (≈ 57°), past which a G1 does not recover.
    pub max_tilt_rad: f32,
    /// Allowed overshoot of a joint past its URDF position limit (rad). 0.1.
    pub joint_limit_margin_rad: f32,
    /// Largest joint speed as a multiple of the URDF velocity limit. 1.5.
    pub joint_velocity_factor: f32,
    /// For tasks that observe objects: the longest time without a localization update while
    /// the policy runs (s). 1.0.
    pub perception_timeout_s: f32,
    /// The watchdog damps the motors when the control loop has not ticked for this long (ms).
    /// 100 ms: five missed ticks.
    pub watchdog_ms: f32,
}

impl Default for DeployConfig {
    fn default() -> Self {
        Self {
            control_hz: 50.0,
            damping_s: 0.5,
            damping_kd: 2.0,
            soft_start_s: 2.0,
            hold_s: 0.0,
            wait_for_start: true,
            max_policy_s: 0.0,
            safety: SafetyConfig {
                max_state_age_ms: 50.0,
                max_tilt_rad: 1.0,
                joint_limit_margin_rad: 0.1,
                joint_velocity_factor: 1.5,
                perception_timeout_s: 1.0,
                watchdog_ms: 100.0,
            },
            perception: PerceptionConfig::default(),
        }
    }
}

impl DeployConfig {
    /// Checks every value, naming the key and what is expected.
    pub fn validate(&self) -> anyhow::Result<()> {
        let s = &self.safety;
        check_positive([
            ("deploy.control_hz", self.control_hz),
            ("deploy.damping_kd", self.damping_kd),
            ("deploy.safety.max_state_age_ms", s.max_state_age_ms),
            ("deploy.safety.max_tilt_rad", s.max_tilt_rad),
            ("deploy.safety.joint_velocity_factor", s.joint_velocity_factor),
            ("deploy.safety.perception_timeout_s", s.perception_timeout_s),
            ("deploy.safety.watchdog_ms", s.watchdog_ms),
        ])?;
        check_non_negative([
            ("deploy.damping_s", self.damping_s),
            ("deploy.soft_start_s", self.soft_start_s),
            ("deploy.hold_s", self.hold_s),
            ("deploy.max_policy_s", self.max_policy_s),
            ("deploy.safety.joint_limit_margin_rad", s.joint_limit_margin_rad),
        ])?;
        anyhow::ensure!(
            s.watchdog_ms > 1000.0 / self.control_hz,
            "deploy.safety.watchdog_ms = {}: expected more than one control period ({:.1} ms at deploy.control_hz = {})",
            s.watchdog_ms,
            1000.0 / self.control_hz,
            self.control_hz
        );
        self.perception.validate()
    }

    /// The control period (s).
    pub fn period_s(&self) -> f64 {
        1.0 / self.control_hz as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_bad_values_name_their_key() {
        DeployConfig::default().validate().unwrap();
        let mut c = DeployConfig::default();
        c.safety.max_tilt_rad = f32::NAN;
        assert!(c.validate().unwrap_err().to_string().contains("deploy.safety.max_tilt_rad"));
        let mut c = DeployConfig::default();
        c.safety.watchdog_ms = 15.0;
        assert!(c.validate().unwrap_err().to_string().contains("one control period"));
        let c = DeployConfig { soft_start_s: -1.0, ..DeployConfig::default() };
        assert!(c.validate().unwrap_err().to_string().contains("deploy.soft_start_s"));
        let mut c = DeployConfig::default();
        c.perception.coarse_offset_m = [0.4, 0.3];
        assert!(c.validate().unwrap_err().to_string().contains("deploy.perception.coarse_offset_m"));
        let mut c = DeployConfig::default();
        c.perception.camera_hz = 0.0;
        assert!(c.validate().unwrap_err().to_string().contains("deploy.perception.camera_hz"));
    }
}
