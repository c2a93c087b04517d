//! Reward composition: from the env's unweighted terms and the style reward to the reward
//! channels the critic(s) learn and the coefficients that combine them.
//!
//! Channels: the *env* channel `r_E` and the *style* channel `r_S`; the total reward is
//! `r = α_E·r_E + α_S·r_S`.
//! * Paper: `r_E = w_G Σ_task wᵢ·dt·rᵢ + w_R Σ_reg wᵢ·dt·rᵢ`, `α_E = 1`, `α_S = w_S` (the `dt`
//!   only with `dt_scaled_weights`, the default; see [`RewardConfig::dt_scaled_weights`]).
//! * Release: `r_E = Σᵢ wᵢ·dt·rᵢ`, `α_E = 1 − c`, `α_S = c`.
//!
//! A single critic learns the total; the dual critic learns the two channels separately and the
//! advantages are combined with the same α.

use crate::config::{Composition, RewardConfig};
use crate::env::{EnvSpec, RewardGroup};
use crate::error::LearnError;

/// Per-term weights aligned with the env's reward columns, and the composition rule.
#[derive(Clone, Debug, PartialEq)]
pub struct RewardComposer {
    composition: Composition,
    /// Effective per-term factor applied to column i in the env channel.
    factors: Vec<f32>,
    only_positive: bool,
    termination_penalty: f32,
}

impl RewardComposer {
    /// Aligns the config's weights with the env's terms; every term needs a weight and every
    /// weight a term.
    pub fn new(cfg: &RewardConfig, spec: &EnvSpec) -> Result<Self, LearnError> {
        for name in cfg.weights.keys() {
            if !spec.reward_terms.iter().any(|t| &t.name == name) {
                let known: Vec<_> = spec.reward_terms.iter().map(|t| t.name.as_str()).collect();
                return Err(LearnError::config(
                    &format!("reward.weights.{name}"),
                    name,
                    &format!("not a reward term of this env (terms: {known:?})"),
                ));
            }
        }
        let mut factors = Vec::with_capacity(spec.reward_terms.len());
        for t in &spec.reward_terms {
            let w = *cfg.weights.get(&t.name).ok_or_else(|| {
                LearnError::config(
                    &format!("reward.weights.{}", t.name),
                    "missing",
                    "every reward term of the env needs a weight",
                )
            })?;
            factors.push(match cfg.composition {
                Composition::Paper => {
                    let group = match t.group {
                        RewardGroup::Task => cfg.task_weight,
                        RewardGroup::Regularization => cfg.regularization_weight,
                    };
                    w * group * if cfg.dt_scaled_weights { spec.dt } else { 1.0 }
                }
                Composition::Release => w * spec.dt,
            });
        }
        Ok(Self {
            composition: cfg.composition,
            factors,
            only_positive: cfg.only_positive,
            termination_penalty: cfg.termination_penalty,
        })
    }

    /// The env channel `r_E` from one env's unweighted terms: the weighted sum, clipped at 0
    /// with `only_positive`, plus the termination penalty when the step `terminated` the
    /// episode (a truncation — time-out or blow-up — is no termination).
    pub fn env_reward(&self, terms: &[f32], terminated: bool) -> f32 {
        let sum: f32 = terms.iter().zip(&self.factors).map(|(r, f)| r * f).sum();
        let sum = if self.only_positive { sum.max(0.0) } else { sum };
        if terminated { sum + self.termination_penalty } else { sum }
    }

    /// The weighted value of each term (for logging), same order as the terms.
    pub fn weighted_terms<'a>(&'a self, terms: &'a [f32]) -> impl Iterator<Item = f32> + 'a {
        terms.iter().zip(&self.factors).map(|(r, f)| r * f)
    }

    /// `(α_E, α_S)` for style weight `w` (w_S in the paper, c in the release).
    pub fn channel_coefs(&self, w: f32) -> (f32, f32) {
        match self.composition {
            Composition::Paper => (1.0, w),
            Composition::Release => (1.0 - w, w),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{LearnConfig, Profile};
    use crate::env::{ObsSchema, RewardTerm};

    fn spec() -> EnvSpec {
        EnvSpec {
            actor_obs: ObsSchema::new([("x", 1)]),
            critic_obs: ObsSchema::new([("x", 1)]),
            action_dim: 1,
            amp_obs: None,
            reward_terms: vec![
                RewardTerm { name: "reach".into(), group: RewardGroup::Task },
                RewardTerm { name: "torque".into(), group: RewardGroup::Regularization },
            ],
            info_names: vec![],
            dt: 0.02,
            action_bounds: None,
        }
    }

    /// r = 0.7·.02·(2·1.5) + 0.7·.02·(−0.1·4) + 0.3·0.8 (paper), the same without the .02
    /// (paper, literal weights) and 0.3·0.8 + 0.7·(2·.02·1.5 − .1·.02·4) (release).
    #[test]
    fn both_compositions_match_hand_computed_totals() {
        let terms = [1.5f32, 4.0];
        for (profile, dt_scaled, want) in [
            (Profile::Paper, true, 0.7 * 0.02 * 3.0 + 0.7 * 0.02 * -0.4 + 0.3 * 0.8),
            (Profile::Paper, false, 0.7 * 3.0 + 0.7 * -0.4 + 0.3 * 0.8),
            (Profile::Official, true, 0.3 * 0.8 + 0.7 * (0.06 - 0.008)),
        ] {
            let mut cfg = LearnConfig::for_profile(profile).reward;
            cfg.dt_scaled_weights = dt_scaled;
            cfg.weights = [("reach".to_string(), 2.0), ("torque".to_string(), -0.1)].into();
            let c = RewardComposer::new(&cfg, &spec()).unwrap();
            let (ae, as_) = c.channel_coefs(0.3);
            let total = ae * c.env_reward(&terms, false) + as_ * 0.8;
            assert!((total - want).abs() < 1e-6, "{profile:?}: {total} vs {want}");
        }
    }

    /// Only-positive clipping: −0.02 + 0.01 = −0.01 is clipped to 0; the termination penalty is
    /// added after the clip, on terminations only.
    #[test]
    fn only_positive_clip_and_termination_penalty() {
        let mut cfg = LearnConfig::for_profile(Profile::Official).reward;
        cfg.weights = [("reach".to_string(), 0.5), ("torque".to_string(), -1.0)].into();
        let terms = [1.0f32, 1.0];
        let plain = RewardComposer::new(&cfg, &spec()).unwrap();
        assert!((plain.env_reward(&terms, false) - (0.01 - 0.02)).abs() < 1e-7);
        cfg.only_positive = true;
        cfg.termination_penalty = -2.0;
        let c = RewardComposer::new(&cfg, &spec()).unwrap();
        assert_eq!(c.env_reward(&terms, false), 0.0);
        assert_eq!(c.env_reward(&terms, true), -2.0);
        assert!((c.env_reward(&[3.0, 0.0], true) - (0.03 - 2.0)).abs() < 1e-6);
    }

    #[test]
    fn missing_and_unknown_weights_are_named() {
        let mut cfg = LearnConfig::default().reward;
        cfg.weights = [("reach".to_string(), 1.0)].into();
        let e = RewardComposer::new(&cfg, &spec()).unwrap_err().to_string();
        assert!(e.contains("reward.weights.torque"), "{e}");
        cfg.weights.insert("torque".into(), 1.0);
        cfg.weights.insert("jump".into(), 1.0);
        let e = RewardComposer::new(&cfg, &spec()).unwrap_err().to_string();
        assert!(e.contains("reward.weights.jump"), "{e}");
    }
}
