//! r^{G_styleLoco} (paper appendix "Stylized Locomotion"): tracking of the commanded planar
//! velocity and yaw rate, both in the pelvis frame (spec §4.6),
//!
//! r_lin = exp(−‖v_xy − c_xy‖² / σ²),   r_ang = exp(−(ω_z − c_ω)² / σ²),   σ² = 0.25,
//!
//! i.e. the paper's exp(−4·err²), weighted 1.0 and 0.5 (the release: 3.0 and 1.5, the same
//! 2 : 1 ratio). The command is the env's [`physhsi_core::task::Snapshot::task_state`].

use physhsi_core::config::check_positive;
use physhsi_core::task::{Reward, RewardGroup, Snapshot};
use serde::{Deserialize, Serialize};

/// Weights and width of the tracking terms (`[task.rewards]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingRewardConfig {
    /// Weight of r_lin (paper 1.0, release 3.0).
    pub lin_weight: f32,
    /// Weight of r_ang (paper 0.5, release 1.5).
    pub ang_weight: f32,
    /// σ² of both exponentials (0.25: the paper's factor 4).
    pub sigma_sq: f32,
}

impl TrackingRewardConfig {
    /// The paper's weights.
    pub fn paper() -> Self {
        Self { lin_weight: 1.0, ang_weight: 0.5, sigma_sq: 0.25 }
    }

    /// The release's weights (spec §4.6).
    pub fn official() -> Self {
        Self { lin_weight: 3.0, ang_weight: 1.5, ..Self::paper() }
    }

    /// Checks the width; errors name the key.
    pub fn validate(&self) -> anyhow::Result<()> {
        check_positive([("task.rewards.sigma_sq", self.sigma_sq)])
    }
}

/// The command (v_x, v_y, ω_z) of a snapshot; zeros when the env published none.
pub fn command(s: &Snapshot) -> [f32; 3] {
    match s.task_state.as_slice() {
        [x, y, w, ..] => [*x, *y, *w],
        _ => [0.0; 3],
    }
}

/// r_lin: tracking of the commanded planar velocity.
#[derive(Debug, Clone)]
pub struct LinVelTracking {
    sigma_sq: f32,
}

impl LinVelTracking {
    /// The term with `cfg`'s width.
    pub fn new(cfg: &TrackingRewardConfig) -> Self {
        Self { sigma_sq: cfg.sigma_sq }
    }
}

impl Reward for LinVelTracking {
    fn name(&self) -> &str {
        "tracking_lin_vel"
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        let [cx, cy, _] = command(s);
        let v = s.base.lin_vel_local();
        let err = (v.x - cx).powi(2) + (v.y - cy).powi(2);
        (-err / self.sigma_sq).exp()
    }
}

/// r_ang: tracking of the commanded yaw rate.
#[derive(Debug, Clone)]
pub struct AngVelTracking {
    sigma_sq: f32,
}

impl AngVelTracking {
    /// The term with `cfg`'s width.
    pub fn new(cfg: &TrackingRewardConfig) -> Self {
        Self { sigma_sq: cfg.sigma_sq }
    }
}

impl Reward for AngVelTracking {
    fn name(&self) -> &str {
        "tracking_ang_vel"
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        let [.., cw] = command(s);
        let err = (s.base.ang_vel_local().z - cw).powi(2);
        (-err / self.sigma_sq).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use physhsi_core::task::test_support::resting_snapshot;
    use physhsi_math::{Quat, Vec3};

    fn walking(world_vel: Vec3, yaw_rate: f32, heading: f32, cmd: [f32; 3]) -> Snapshot {
        let mut s = resting_snapshot();
        s.base.rot = Quat::from_axis_angle(&Vec3::z_axis(), heading);
        s.base.lin_vel = world_vel;
        s.base.ang_vel = Vec3::new(0.0, 0.0, yaw_rate);
        s.task_state = cmd.to_vec();
        s
    }

    #[test]
    fn the_linear_term_reads_the_velocity_in_the_pelvis_frame() {
        let r = LinVelTracking::new(&TrackingRewardConfig::paper());
        // Facing world +y, walking along world +y at 0.5 m/s: forward 0.5 in the pelvis frame.
        let s = walking(Vec3::new(0.0, 0.5, 0.0), 0.0, std::f32::consts::FRAC_PI_2, [0.5, 0.0, 0.0]);
        assert!((r.compute(&s) - 1.0).abs() < 1e-5);
        // Command 0.8 forward, 0.1 left; moving 0.5 forward: err² = 0.09 + 0.01 = 0.1 → e^(−0.4).
        let s = walking(Vec3::new(0.0, 0.5, 0.0), 0.0, std::f32::consts::FRAC_PI_2, [0.8, 0.1, 0.0]);
        assert!((r.compute(&s) - (-0.4f32).exp()).abs() < 1e-5, "{}", r.compute(&s));
    }

    #[test]
    fn the_angular_term_is_the_paper_exponential_of_the_yaw_rate_error() {
        let r = AngVelTracking::new(&TrackingRewardConfig::paper());
        let s = walking(Vec3::zeros(), 0.1, 0.3, [0.0, 0.0, 0.4]);
        // err = 0.3 → exp(−4·0.09) = e^(−0.36).
        assert!((r.compute(&s) - (-0.36f32).exp()).abs() < 1e-5, "{}", r.compute(&s));
        // Standing still under a zeroed command earns the whole term.
        assert!((r.compute(&walking(Vec3::zeros(), 0.0, 0.0, [0.0; 3])) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn no_published_command_reads_as_standing_still() {
        let mut s = walking(Vec3::new(0.3, 0.0, 0.0), 0.0, 0.0, [0.0; 3]);
        s.task_state.clear();
        assert_eq!(command(&s), [0.0; 3]);
        let r = LinVelTracking::new(&TrackingRewardConfig::paper());
        assert!((r.compute(&s) - (-0.36f32).exp()).abs() < 1e-5);
    }

    #[test]
    fn the_release_keeps_the_paper_ratio_at_three_times_the_weight() {
        let (p, o) = (TrackingRewardConfig::paper(), TrackingRewardConfig::official());
        assert_eq!((o.lin_weight / p.lin_weight, o.ang_weight / p.ang_weight), (3.0, 3.0));
        assert_eq!(p.lin_weight / p.ang_weight, 2.0);
    }
}
