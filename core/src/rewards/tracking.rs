//! Reference-tracking shaping (`[rewards.tracking]`): a DeepMimic-style imitation term that
//! rewards the state for being where the clip an episode re-enacts is at the same instant.
//!
//! Not part of the paper (whose style signal is the discriminator alone, weight 0 here by
//! default). It is a lever for small compute: AMP only says whether a motion looks like the data,
//! and a policy that never reaches a seated pose never learns that sitting is rewarded (issue 11:
//! holding a seated pose needs actions 3–4× larger than any the policy explores). The term
//! gives a dense gradient toward the clip's poses from every episode that follows a clip
//! ([`crate::task::TaskEnv::tracked_clip`]): reference-state starts and default starts placed
//! as a clip starts.
//!
//! r = s_q · exp(−k_q Σ_j (q_j − q̂_j)²) + (1 − s_q) · exp(−k_p ‖p − p̂‖² − k_ψ (ψ − ψ̂)²)
//!
//! with q̂ the clip's joint positions, p̂ / ψ̂ its pelvis position and heading placed relative to
//! the task object as in the clip (DeepMimic's pose and root terms; its scales 2 and 10). With
//! no object in the clip the pose term alone counts. Episodes without a clip get 0.

use crate::config::check_non_negative;
use crate::task::{Reward, RewardGroup, Snapshot};
use physhsi_math::{heading, wrap_angle};
use serde::{Deserialize, Serialize};

/// Name of the term in logs and `learn.reward.weights`.
pub const TRACKING_TERM: &str = "reference_tracking";

/// Weight and scales of the tracking term (`[rewards.tracking]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingConfig {
    /// Weight of the term among the task terms; 0 (the default, the paper) leaves it out.
    pub weight: f32,
    /// Share s_q of the joint-pose part (DeepMimic's 0.65 pose share, the rest given to the
    /// pelvis here).
    pub joint_share: f32,
    /// k_q, per rad² summed over the 29 joints (DeepMimic 2).
    pub joint_scale: f32,
    /// k_p, per m² (DeepMimic's root/centre-of-mass scale 10).
    pub pelvis_scale: f32,
    /// k_ψ, per rad² of heading error.
    pub heading_scale: f32,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self { weight: 0.0, joint_share: 0.6, joint_scale: 2.0, pelvis_scale: 10.0, heading_scale: 2.0 }
    }
}

impl TrackingConfig {
    /// Refuses weights and scales that make the term meaningless, naming the key.
    pub fn validate(&self) -> anyhow::Result<()> {
        check_non_negative([
            ("rewards.tracking.weight", self.weight),
            ("rewards.tracking.joint_scale", self.joint_scale),
            ("rewards.tracking.pelvis_scale", self.pelvis_scale),
            ("rewards.tracking.heading_scale", self.heading_scale),
        ])?;
        anyhow::ensure!(
            (0.0..=1.0).contains(&self.joint_share),
            "rewards.tracking.joint_share = {}: expected a share in [0, 1]",
            self.joint_share
        );
        Ok(())
    }

    /// The term, when its weight is positive.
    pub fn term(&self) -> Option<crate::task::WeightedReward> {
        (self.weight > 0.0)
            .then(|| crate::task::WeightedReward::new(ReferenceTracking { cfg: self.clone() }, self.weight))
    }
}

/// The tracking term.
#[derive(Debug, Clone)]
pub struct ReferenceTracking {
    cfg: TrackingConfig,
}

impl ReferenceTracking {
    /// The term with `cfg`'s scales.
    pub fn new(cfg: TrackingConfig) -> Self {
        Self { cfg }
    }
}

impl Reward for ReferenceTracking {
    fn name(&self) -> &str {
        TRACKING_TERM
    }

    fn group(&self) -> RewardGroup {
        RewardGroup::Task
    }

    fn compute(&self, s: &Snapshot) -> f32 {
        let Some(target) = &s.reference else { return 0.0 };
        let c = &self.cfg;
        let joint_err: f32 = s.q.iter().zip(&target.q).map(|(q, r)| (q - r) * (q - r)).sum();
        let pose = (-c.joint_scale * joint_err).exp();
        match target.pelvis {
            Some(p) => {
                let pos_err = (s.base.pos - p.pos).norm_squared();
                let yaw_err = wrap_angle(heading(&s.base.rot) - p.heading);
                let root = (-c.pelvis_scale * pos_err - c.heading_scale * yaw_err * yaw_err).exp();
                c.joint_share * pose + (1.0 - c.joint_share) * root
            }
            None => pose,
        }
    }

    fn reads_reference(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::test_support::resting_snapshot;
    use crate::task::{NUM_JOINTS, ReferencePelvis, ReferenceTarget};
    use physhsi_math::{Quat, Vec3};

    fn term() -> ReferenceTracking {
        ReferenceTracking::new(TrackingConfig::default())
    }

    #[test]
    fn an_episode_without_a_clip_earns_nothing() {
        assert_eq!(term().compute(&resting_snapshot()), 0.0);
    }

    /// Hand-computed: joints 0.1 rad off on 4 joints (Σ = 0.04), pelvis 0.2 m off (0.04 m²),
    /// heading 0.5 rad off: 0.6·e^(−0.08) + 0.4·e^(−0.4 − 0.5).
    #[test]
    fn the_value_matches_the_formula() {
        let mut s = resting_snapshot();
        s.base.rot = Quat::from_axis_angle(&nalgebra::Vector3::z_axis(), 0.3);
        let mut q = [0.0; NUM_JOINTS];
        for j in [0, 5, 12, 20] {
            q[j] = 0.1;
        }
        let pelvis = ReferencePelvis { pos: s.base.pos + Vec3::new(0.0, 0.2, 0.0), heading: -0.2 };
        s.reference = Some(ReferenceTarget { q, pelvis: Some(pelvis) });
        let expected = 0.6 * (-0.08f32).exp() + 0.4 * (-0.4f32 - 0.5).exp();
        assert!((term().compute(&s) - expected).abs() < 1e-5, "{} vs {expected}", term().compute(&s));
        // Without an object only the pose part counts, at full share.
        s.reference = Some(ReferenceTarget { q, pelvis: None });
        assert!((term().compute(&s) - (-0.08f32).exp()).abs() < 1e-6);
    }

    #[test]
    fn the_heading_error_wraps() {
        let mut s = resting_snapshot();
        s.base.rot = Quat::from_axis_angle(&nalgebra::Vector3::z_axis(), 3.1);
        let pelvis = ReferencePelvis { pos: s.base.pos, heading: -3.1 };
        s.reference = Some(ReferenceTarget { q: s.q, pelvis: Some(pelvis) });
        let gap = 2.0 * std::f32::consts::PI - 6.2;
        let expected = 0.6 + 0.4 * (-2.0 * gap * gap).exp();
        assert!((term().compute(&s) - expected).abs() < 1e-5);
    }

    #[test]
    fn the_term_is_left_out_at_weight_zero_and_bad_values_are_named() {
        assert!(TrackingConfig::default().term().is_none());
        let on = TrackingConfig { weight: 0.5, ..TrackingConfig::default() };
        assert_eq!(on.term().map(|w| w.weight), Some(0.5));
        let bad = TrackingConfig { joint_share: 1.5, ..TrackingConfig::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("rewards.tracking.joint_share = 1.5"));
        let bad = TrackingConfig { pelvis_scale: -1.0, ..TrackingConfig::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("pelvis_scale"));
    }
}
