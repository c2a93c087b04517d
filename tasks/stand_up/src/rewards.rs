//! The stand_up task rewards, paper and release.
//!
//! Paper (appendix "Stand Up"): r^G = r^standup + r^loco_tar with
//! - r^standup = 3.0 if p_z > 0.72, else 3.0·exp(−5(0.72 − p_z)) — the term
//!   exp(−5·max(0, 0.72 − p_z)) with weight 3.0 ([`StandUpReward`]);
//! - r^loco_tar = 0.5·exp(−5(0.85 − d′·v_xy)²) + 0.5·exp(−0.75|Δθ(d′, d_b)|), d′ the horizontal
//!   unit direction from the base to the target (the kit's r_loco with weights 0.5 / 0.5).
//!
//! As printed, r^loco_tar never saturates: a robot standing on the target earns ≈ 0.51 (speed
//! term e^{−5·0.85²} ≈ 0.03) and one walking through it at 0.85 m/s 1.0, so the printed form
//! rewards walking past the goal, and the paper's success test needs the robot *at* it. The
//! default saturates it at its maximum (1.0) within `near_distance` (0.5 m, the release's
//! marker radius); `near_distance = 0` is the literal form.
//!
//! Release (spec §4.5): standup_task as above (weight 3.0); loco_task with weights 1.0 / 1.0,
//! 0 while the chair is within 1.5 m horizontally, 2.0 within 0.5 m of the marker (weight 1.0);
//! loco_near_task = 0.2·exp(−2d) + 0.4·exp(−5‖v‖) + 0.4·exp(−5‖ω‖) within 0.5 m of the marker
//! (weight 1.0; not in the paper, weight 0 there).

use physhsi_core::config::{check_non_negative, check_positive};
use physhsi_core::task::kit::approach::{ApproachConfig, ApproachReward, ApproachWeights};
pub use physhsi_core::task::kit::forms::{RewardForm, YawError};
use physhsi_core::task::{Reward, RewardGroup, Snapshot};
use serde::{Deserialize, Serialize};

/// Name of the chair object in the scene.
pub const CHAIR: &str = "chair";
/// Name of the goal marker in the scene (visual only: it never collides).
pub const TARGET: &str = "target";

/// Parameters of the task terms (`[task.rewards]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StandUpRewardConfig {
    /// Paper or release formulas.
    pub form: RewardForm,
    /// Yaw-error form of the paper formula (the release always wraps).
    pub yaw_error: YawError,
    /// Pelvis height at which r^standup saturates (0.72 m).
    pub standup_height: f32,
    /// Target walking speed toward the goal (0.85 m/s).
    pub target_speed: f32,
    /// Within this horizontal distance of the goal r^loco_tar saturates and loco_near is paid
    /// (0.5 m; 0 = the paper's literal, never saturating r^loco_tar).
    pub near_distance: f32,
    /// r^loco_tar is 0 while the chair is closer than this horizontally (release 1.5 m; paper
    /// 0 = never gated).
    pub chair_gate: f32,
    /// Weight of r^standup (3.0).
    pub standup_weight: f32,
    /// Weight of r^loco_tar (1.0).
    pub loco_weight: f32,
    /// Weight of loco_near (release 1.0; paper 0).
    pub near_weight: f32,
}

impl StandUpRewardConfig {
    /// The paper's formulas with the saturation fix.
    pub fn paper() -> Self {
        Self {
            form: RewardForm::Paper,
            yaw_error: YawError::Wrapped,
            standup_height: 0.72,
            target_speed: 0.85,
            near_distance: 0.5,
            chair_gate: 0.0,
            standup_weight: 3.0,
            loco_weight: 1.0,
            near_weight: 0.0,
        }
    }

    /// The release's terms and weights.
    pub fn official() -> Self {
        Self { form: RewardForm::Official, chair_gate: 1.5, near_weight: 1.0, ..Self::paper() }
    }

    /// Checks the distances and speeds, naming the key.
    pub fn validate(&self) -> anyhow::Result<()> {
        check_positive([("task.rewards.standup_height", self.standup_height)])?;
        check_non_negative([
            ("task.rewards.target_speed", self.target_speed),
            ("task.rewards.near_distance", self.near_distance),
            ("task.rewards.chair_gate", self.chair_gate),
        ])
    }

    fn approach(&self) -> ApproachConfig {
        let weights = match self.form {
            RewardForm::Paper => ApproachWeights { speed: 0.5, heading: 0.5, saturated: 1.0 },
            RewardForm::Official => ApproachWeights::of_form(RewardForm::Official),
        };
        ApproachConfig {
            form: self.form,
            weights,
            yaw_error: self.yaw_error,
            target_speed: self.target_speed,
            near_distance: self.near_distance,
        }
    }
}

/// r^standup: exp(−5·max(0, h* − p_z)), 1 once the pelvis is at h*.
#[derive(Debug, Clone)]
pub struct StandUpReward {
    height: f32,
}

impl StandUpReward {
    /// The term saturating at pelvis height `height`.
    pub fn new(height: f32) -> Self {
        Self { height }
    }
}

impl Reward for StandUpReward {
    fn name(&self) -> &str {
        "standup"
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        (-5.0 * (self.height - s.base.pos.z).max(0.0)).exp()
    }
}

/// r^loco_tar: the kit's r_loco toward the goal marker, 0 while the chair is within
/// `chair_gate` (release).
#[derive(Debug, Clone)]
pub struct TargetReward {
    approach: ApproachReward,
    chair_gate: f32,
}

impl TargetReward {
    /// The term with `cfg`'s form, weights and gate, logged as `loco`.
    pub fn new(cfg: &StandUpRewardConfig) -> Self {
        Self { approach: ApproachReward::new("loco", TARGET, cfg.approach()), chair_gate: cfg.chair_gate }
    }
}

impl Reward for TargetReward {
    fn name(&self) -> &str {
        self.approach.name()
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        let gated = s.object(CHAIR).is_some_and(|c| (c.pose.pos - s.base.pos).xy().norm() < self.chair_gate);
        if gated { 0.0 } else { self.approach.compute(s) }
    }
}

/// The release's loco_near: standing still at the goal.
#[derive(Debug, Clone)]
pub struct NearTargetReward {
    near_distance: f32,
}

impl NearTargetReward {
    /// The term paid within `near_distance` (horizontal) of the goal.
    pub fn new(near_distance: f32) -> Self {
        Self { near_distance }
    }
}

impl Reward for NearTargetReward {
    fn name(&self) -> &str {
        "loco_near"
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        let Some(target) = s.object(TARGET) else { return 0.0 };
        let d = (target.pose.pos - s.base.pos).xy().norm();
        if d >= self.near_distance {
            return 0.0;
        }
        0.2 * (-2.0 * d).exp()
            + 0.4 * (-5.0 * s.base.lin_vel.norm()).exp()
            + 0.4 * (-5.0 * s.base.ang_vel.norm()).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};
    use physhsi_core::task::test_support::resting_snapshot;
    use physhsi_core::task::{ObjectSnapshot, Pose};
    use physhsi_math::{Quat, Vec3};

    fn with(mut s: Snapshot, name: &str, x: f32, y: f32) -> Snapshot {
        s.objects.push(ObjectSnapshot {
            name: name.into(),
            pose: Pose::new(Vec3::new(x, y, 0.4), Quat::identity()),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            half_extents: Vec3::new(0.2, 0.2, 0.01),
            enabled: true,
        });
        s
    }

    fn close(a: f32, b: f32) {
        assert!((a - b).abs() < 1e-5, "{a} != {b}");
    }

    #[test]
    fn standup_matches_the_paper_formula() {
        let r = StandUpReward::new(0.72);
        let mut s = resting_snapshot();
        s.base.pos.z = 0.45;
        close(r.compute(&s), (-5.0f32 * 0.27).exp());
        s.base.pos.z = 0.8;
        close(r.compute(&s), 1.0);
        // With the weight 3.0: the paper's 3.0·exp(−5(0.72 − 0.45)) = 3·e^{−1.35} = 0.77772.
        s.base.pos.z = 0.45;
        close(3.0 * r.compute(&s), 0.77772);
    }

    /// Robot at the origin facing +x walking 0.5 m/s along +x; the goal 3 m away at 45°.
    fn walking_toward_a_goal_at_45_degrees() -> Snapshot {
        let mut s = with(resting_snapshot(), TARGET, 3.0, 3.0);
        s.base.lin_vel = Vec3::new(0.5, 0.0, 0.0);
        s
    }

    #[test]
    fn loco_tar_matches_the_paper_and_release_formulas() {
        let s = walking_toward_a_goal_at_45_degrees();
        let speed = (-5.0 * (0.85f32 - 0.5 * std::f32::consts::FRAC_1_SQRT_2).powi(2)).exp();
        let heading = (-0.75 * std::f32::consts::FRAC_PI_4).exp();
        close(TargetReward::new(&StandUpRewardConfig::paper()).compute(&s), 0.5 * speed + 0.5 * heading);
        close(TargetReward::new(&StandUpRewardConfig::official()).compute(&s), speed + heading);
    }

    #[test]
    fn the_release_gates_loco_tar_near_the_chair_and_the_paper_does_not() {
        let s = with(walking_toward_a_goal_at_45_degrees(), CHAIR, -1.0, 0.5);
        assert_eq!(TargetReward::new(&StandUpRewardConfig::official()).compute(&s), 0.0);
        let paper = TargetReward::new(&StandUpRewardConfig::paper());
        let ungated = paper.compute(&walking_toward_a_goal_at_45_degrees());
        assert!(ungated > 0.4);
        close(paper.compute(&s), ungated);
        // 1.6 m from the chair: past the gate.
        let s = with(walking_toward_a_goal_at_45_degrees(), CHAIR, -1.6, 0.0);
        let release = TargetReward::new(&StandUpRewardConfig::official());
        close(release.compute(&s), release.compute(&walking_toward_a_goal_at_45_degrees()));
    }

    /// The fix's reason: at the goal, the printed form pays less than walking through it; the
    /// saturated form pays its maximum there.
    #[test]
    fn saturation_rewards_being_at_the_goal_and_the_literal_form_rewards_walking_past_it() {
        let mut at_goal = with(resting_snapshot(), TARGET, 0.2, 0.0);
        at_goal.base.lin_vel = Vec3::zeros();
        let mut passing = with(resting_snapshot(), TARGET, 1.0, 0.0);
        passing.base.lin_vel = Vec3::new(0.85, 0.0, 0.0);
        let fixed = TargetReward::new(&StandUpRewardConfig::paper());
        let literal =
            TargetReward::new(&StandUpRewardConfig { near_distance: 0.0, ..StandUpRewardConfig::paper() });
        close(fixed.compute(&at_goal), 1.0);
        close(fixed.compute(&passing), 1.0);
        close(literal.compute(&at_goal), 0.5 * (-5.0f32 * 0.85 * 0.85).exp() + 0.5);
        assert!(literal.compute(&passing) > literal.compute(&at_goal) + 0.4);
        close(TargetReward::new(&StandUpRewardConfig::official()).compute(&at_goal), 2.0);
    }

    #[test]
    fn loco_near_matches_the_release_formula_within_half_a_metre() {
        let r = NearTargetReward::new(0.5);
        let mut s = with(resting_snapshot(), TARGET, 0.3, 0.4);
        s.base.lin_vel = Vec3::new(0.1, 0.0, 0.0);
        s.base.ang_vel = Vec3::new(0.0, 0.0, 0.2);
        // d = 0.5: outside (the release's test is d < 0.5).
        assert_eq!(r.compute(&s), 0.0);
        s.objects[0].pose.pos = Vec3::new(0.3, 0.0, 0.75);
        let want = 0.2 * (-2.0f32 * 0.3).exp() + 0.4 * (-0.5f32).exp() + 0.4 * (-1.0f32).exp();
        close(r.compute(&s), want);
        // No goal in the scene: nothing.
        assert_eq!(r.compute(&resting_snapshot()), 0.0);
    }

    #[test]
    fn the_heading_term_uses_the_direction_to_the_goal() {
        // Goal straight behind a robot that faces +x: heading error π.
        let mut s = with(resting_snapshot(), TARGET, -3.0, 0.0);
        s.base.rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.0);
        let speed = (-5.0f32 * 0.85 * 0.85).exp();
        close(
            TargetReward::new(&StandUpRewardConfig::paper()).compute(&s),
            0.5 * speed + 0.5 * (-0.75 * std::f32::consts::PI).exp(),
        );
    }
}
