//! The regularization terms r_R: joint velocity, acceleration, torques, limits and action rate.
//!
//! Weights: the paper's table (dof velocity −2e-4, dof acceleration −1e-7, dof position limits
//! −5.0, dof velocity limits −1e-3, torques −1e-4, torque limits −0.1, action rate −0.03); the
//! release differs in the torque-limit weight (−0.03 in the HSI tasks). The paper gives no
//! formula for "torques"; its weight −1e-4 is the release's, which the release applies to
//! Σ (τ/kp)² (spec §4.1). Applied to the plain Σ τ² that weight is 400–90 000× stronger per
//! joint (kp 20–300, issue 7, F4), so both profiles normalize by kp; the plain Σ τ² stays
//! selectable (`torques_normalized_by_kp = false`).

use crate::profile::Profile;
use crate::task::{JointVec, NUM_JOINTS, Reward, RewardGroup, Snapshot, WeightedReward};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Joint limits and gains the regularization terms compare against (from the robot model).
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad).
    pub pos_lower: JointVec,
    /// Upper position limit (rad).
    pub pos_upper: JointVec,
    /// Velocity limit (rad/s).
    pub velocity: JointVec,
    /// Effort (torque) limit (N·m).
    pub effort: JointVec,
    /// Proportional gain kp (N·m/rad), for the kp-normalized torque penalty.
    pub kp: JointVec,
}

/// Weights and soft-limit fractions of the regularization terms (`[rewards.regularization]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegularizationConfig {
    /// Σ q̇² weight.
    pub dof_vel: f32,
    /// Σ ((q̇_prev − q̇)/dt)² weight.
    pub dof_acc: f32,
    /// Σ τ² (or Σ (τ/kp)²) weight.
    pub torques: f32,
    /// Divide τ by kp in the torque penalty (release, and the paper's weight is the release's);
    /// `false` gives the plain Σ τ².
    pub torques_normalized_by_kp: bool,
    /// Σ (a_{t−1} − a_t)² weight.
    pub action_rate: f32,
    /// Σ of the amount beyond the soft position limits, weight.
    pub dof_pos_limits: f32,
    /// Σ max(0, |q̇| − f·v_max) weight.
    pub dof_vel_limits: f32,
    /// Σ max(0, |τ_raw| − f·τ_max) weight.
    pub torque_limits: f32,
    /// Soft position range as a fraction of the URDF range about its midpoint (0.9).
    pub soft_dof_pos_limit: f32,
    /// Soft velocity limit as a fraction of the URDF velocity limit (0.8).
    pub soft_dof_vel_limit: f32,
    /// Soft torque limit as a fraction of the effort limit (0.95).
    pub soft_torque_limit: f32,
}

impl RegularizationConfig {
    /// The paper's table (`Paper`) or the release's HSI-task values (`Official`).
    pub fn for_profile(profile: Profile) -> Self {
        let paper = Self {
            dof_vel: -2e-4,
            dof_acc: -1e-7,
            torques: -1e-4,
            torques_normalized_by_kp: true,
            action_rate: -0.03,
            dof_pos_limits: -5.0,
            dof_vel_limits: -1e-3,
            torque_limits: -0.1,
            soft_dof_pos_limit: 0.9,
            soft_dof_vel_limit: 0.8,
            soft_torque_limit: 0.95,
        };
        match profile {
            Profile::Paper => paper,
            Profile::Official => Self { torque_limits: -0.03, ..paper },
        }
    }
}

/// One regularization term; [`regularization_rewards`] builds all of them with their weights.
#[derive(Debug, Clone)]
pub struct RegularizationTerm {
    kind: Kind,
    limits: Arc<JointLimits>,
    cfg: RegularizationConfig,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    DofVel,
    DofAcc,
    Torques,
    ActionRate,
    DofPosLimits,
    DofVelLimits,
    TorqueLimits,
}

const ALL_KINDS: [Kind; 7] = [
    Kind::DofVel,
    Kind::DofAcc,
    Kind::Torques,
    Kind::ActionRate,
    Kind::DofPosLimits,
    Kind::DofVelLimits,
    Kind::TorqueLimits,
];

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::DofVel => "dof_vel",
            Kind::DofAcc => "dof_acc",
            Kind::Torques => "torques",
            Kind::ActionRate => "action_rate",
            Kind::DofPosLimits => "dof_pos_limits",
            Kind::DofVelLimits => "dof_vel_limits",
            Kind::TorqueLimits => "torque_limits",
        }
    }

    fn weight(self, cfg: &RegularizationConfig) -> f32 {
        match self {
            Kind::DofVel => cfg.dof_vel,
            Kind::DofAcc => cfg.dof_acc,
            Kind::Torques => cfg.torques,
            Kind::ActionRate => cfg.action_rate,
            Kind::DofPosLimits => cfg.dof_pos_limits,
            Kind::DofVelLimits => cfg.dof_vel_limits,
            Kind::TorqueLimits => cfg.torque_limits,
        }
    }
}

fn sum_over_joints(f: impl Fn(usize) -> f32) -> f32 {
    (0..NUM_JOINTS).map(f).sum()
}

impl Reward for RegularizationTerm {
    fn name(&self) -> &str {
        self.kind.name()
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Regularization
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        let l = &*self.limits;
        let c = &self.cfg;
        match self.kind {
            Kind::DofVel => sum_over_joints(|j| s.qd[j] * s.qd[j]),
            Kind::DofAcc => sum_over_joints(|j| ((s.qd_prev[j] - s.qd[j]) / s.dt).powi(2)),
            Kind::Torques => sum_over_joints(|j| {
                let t = if c.torques_normalized_by_kp { s.tau[j] / l.kp[j] } else { s.tau[j] };
                t * t
            }),
            Kind::ActionRate => sum_over_joints(|j| (s.prev_action[j] - s.action[j]).powi(2)),
            Kind::DofPosLimits => sum_over_joints(|j| {
                let mid = 0.5 * (l.pos_lower[j] + l.pos_upper[j]);
                let half = 0.5 * (l.pos_upper[j] - l.pos_lower[j]) * c.soft_dof_pos_limit;
                let (lo, hi) = (mid - half, mid + half);
                (lo - s.q[j]).max(0.0) + (s.q[j] - hi).max(0.0)
            }),
            Kind::DofVelLimits => {
                sum_over_joints(|j| (s.qd[j].abs() - c.soft_dof_vel_limit * l.velocity[j]).max(0.0))
            }
            Kind::TorqueLimits => {
                sum_over_joints(|j| (s.tau_raw[j].abs() - c.soft_torque_limit * l.effort[j]).max(0.0))
            }
        }
    }
}

/// All seven regularization terms with their configured weights (terms with weight 0 are
/// still built, so their values are logged).
pub fn regularization_rewards(cfg: &RegularizationConfig, limits: Arc<JointLimits>) -> Vec<WeightedReward> {
    ALL_KINDS
        .iter()
        .map(|&kind| WeightedReward {
            term: Box::new(RegularizationTerm { kind, limits: limits.clone(), cfg: cfg.clone() }),
            weight: kind.weight(cfg),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::test_support::resting_snapshot;

    fn limits() -> Arc<JointLimits> {
        Arc::new(JointLimits {
            pos_lower: [-1.0; NUM_JOINTS],
            pos_upper: [1.0; NUM_JOINTS],
            velocity: [10.0; NUM_JOINTS],
            effort: [20.0; NUM_JOINTS],
            kp: [100.0; NUM_JOINTS],
        })
    }

    fn term_values(cfg: &RegularizationConfig, s: &Snapshot) -> Vec<(String, f32, f32)> {
        regularization_rewards(cfg, limits())
            .into_iter()
            .map(|w| (w.term.name().to_string(), w.term.compute(s), w.weight))
            .collect()
    }

    fn value(cfg: &RegularizationConfig, s: &Snapshot, name: &str) -> f32 {
        term_values(cfg, s).into_iter().find(|(n, _, _)| n == name).map(|(_, v, _)| v).unwrap()
    }

    #[test]
    fn a_state_at_rest_inside_the_limits_costs_nothing() {
        let s = resting_snapshot();
        for (name, v, _) in term_values(&RegularizationConfig::for_profile(Profile::Paper), &s) {
            assert_eq!(v, 0.0, "{name}");
        }
    }

    #[test]
    fn each_term_matches_a_hand_computed_value() {
        let cfg = RegularizationConfig::for_profile(Profile::Paper);
        let mut s = resting_snapshot();
        s.qd[0] = 2.0;
        s.qd[1] = -9.0; // |q̇| = 9 > 0.8·10 = 8 → 1 over the soft limit
        s.qd_prev[0] = 1.0; // (1 − 2)/0.02 = −50 → 2500; joint 1: (0 + 9)/0.02 = 450 → 202500
        s.tau[2] = 10.0;
        s.tau_raw[2] = 25.0; // 25 − 0.95·20 = 6 over
        s.action[3] = 0.5;
        s.prev_action[3] = -0.5; // (−1)² = 1
        s.q[4] = 0.95; // soft range ±0.9 → 0.05 beyond
        s.q[5] = -1.2; // 0.3 beyond
        assert!((value(&cfg, &s, "dof_vel") - (4.0 + 81.0)).abs() < 1e-4);
        assert!((value(&cfg, &s, "dof_acc") - (2500.0 + 202_500.0)).abs() < 1e-1);
        // Both profiles: (τ/kp)² = (10/100)² = 0.01 (issue 7, F4); the plain form gives τ² = 100.
        assert!((value(&cfg, &s, "torques") - 0.01).abs() < 1e-7);
        let plain = RegularizationConfig { torques_normalized_by_kp: false, ..cfg.clone() };
        assert!((value(&plain, &s, "torques") - 100.0).abs() < 1e-4);
        assert!((value(&cfg, &s, "action_rate") - 1.0).abs() < 1e-6);
        assert!((value(&cfg, &s, "dof_pos_limits") - 0.35).abs() < 1e-5);
        assert!((value(&cfg, &s, "dof_vel_limits") - 1.0).abs() < 1e-5);
        assert!((value(&cfg, &s, "torque_limits") - 6.0).abs() < 1e-5);
        let official = RegularizationConfig::for_profile(Profile::Official);
        assert!((value(&official, &s, "torques") - 0.01).abs() < 1e-7);
    }

    #[test]
    fn weights_follow_the_paper_table_and_the_release() {
        let paper = term_values(&RegularizationConfig::for_profile(Profile::Paper), &resting_snapshot());
        let weight = |v: &Vec<(String, f32, f32)>, n: &str| v.iter().find(|t| t.0 == n).unwrap().2;
        assert_eq!(weight(&paper, "dof_vel"), -2e-4);
        assert_eq!(weight(&paper, "dof_acc"), -1e-7);
        assert_eq!(weight(&paper, "torques"), -1e-4);
        assert_eq!(weight(&paper, "torque_limits"), -0.1);
        assert_eq!(weight(&paper, "action_rate"), -0.03);
        assert_eq!(weight(&paper, "dof_pos_limits"), -5.0);
        assert_eq!(weight(&paper, "dof_vel_limits"), -1e-3);
        let official =
            term_values(&RegularizationConfig::for_profile(Profile::Official), &resting_snapshot());
        assert_eq!(weight(&official, "torque_limits"), -0.03);
        for w in regularization_rewards(&RegularizationConfig::for_profile(Profile::Paper), limits()) {
            assert_eq!(w.term.group(), RewardGroup::Regularization);
            assert!(w.weight < 0.0, "{w:?} must be a penalty");
        }
    }
}
