//! Learning configuration: serde + TOML, paper defaults, and the `official` profile that
//! switches every key where the release disagrees with the paper (`official_implementation.md`
//! §3.4–3.6, §7, §13).
//!
//! A TOML file may set `profile = "official"`; the keys it sets are laid over that profile's
//! defaults, so a file only lists what it changes. Unknown keys are errors.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::activation::Activation;
use crate::error::LearnError;
use crate::losses::DiscObjective;
pub use crate::offpolicy::OffPolicyConfig;

pub use physhsi_profile::Profile;

/// Everything the learner needs to know.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnConfig {
    /// The profile these values started from.
    pub profile: Profile,
    /// Run seed: fixes networks, sampling, minibatches and the env streams.
    pub seed: u64,
    /// The learner: on-policy PPO (paper, release) or the off-policy actor-critic.
    pub algorithm: Algorithm,
    /// Rollout steps per env per iteration (100).
    pub steps_per_env: usize,
    /// Iterations to train.
    pub iterations: usize,
    /// Checkpoint every this many iterations (500); 0 = only at the end.
    pub save_every: usize,
    /// Networks.
    pub networks: NetworkConfig,
    /// PPO.
    pub ppo: PpoConfig,
    /// L2C2 smoothness.
    pub l2c2: L2c2Config,
    /// AMP discriminator.
    pub amp: AmpConfig,
    /// Behaviour cloning of the policy mean on the env's reference actions (PPO).
    pub reference_actions: ReferenceActionConfig,
    /// Reward composition and weights.
    pub reward: RewardConfig,
    /// The off-policy learner (`algorithm = "off_policy"`).
    pub off_policy: OffPolicyConfig,
}

/// Which learner trains the policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// PPO with the discriminator in its minibatch loop (paper, release).
    Ppo,
    /// Off-policy AMP: replay buffer, twin (optionally distributional) critics, deterministic
    /// squashed actor ([`crate::offpolicy`]).
    OffPolicy,
}

/// Single or dual value function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CriticKind {
    /// One value head for the total reward (release).
    Single,
    /// Paper's "double critic": head 0 for the task + regularization return, head 1 for the
    /// style return, each with its own GAE; advantages combined with the reward weights.
    Dual,
}

/// Actor and critic networks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkConfig {
    /// Actor hidden widths ([512, 256, 256]).
    pub actor_hidden: Vec<usize>,
    /// Critic hidden widths ([512, 256, 256]).
    pub critic_hidden: Vec<usize>,
    /// Hidden activation (ELU).
    pub activation: Activation,
    /// Single or dual critic (paper: dual; release: single).
    pub critic: CriticKind,
    /// Initial action standard deviation (1.0; a raw std parameter as released).
    pub init_std: f32,
    /// Running mean/variance normalization of actor and critic observations (off, as released).
    pub normalize_obs: bool,
}

/// Learning-rate schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LrSchedule {
    /// Adapted from the KL after each minibatch (spec §7.1).
    Adaptive,
    /// Constant.
    Fixed,
}

/// Value used to bootstrap a time-out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bootstrap {
    /// `r += γ·V(s_terminal)` with the env's terminal critic observation (exact).
    TerminalObs,
    /// `r += γ·V(s_t)` with the value of the state the action was taken in (release).
    CurrentValue,
}

/// PPO hyper-parameters (paper table / spec §7.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoConfig {
    /// Initial learning rate (1e-3).
    pub learning_rate: f32,
    /// Schedule (adaptive).
    pub schedule: LrSchedule,
    /// KL target (0.01): lr /1.5 above 2×, ×1.5 below ½×.
    pub desired_kl: f32,
    /// Lower learning-rate bound (1e-5).
    pub lr_min: f32,
    /// Upper learning-rate bound (1e-2).
    pub lr_max: f32,
    /// Epochs per iteration (5).
    pub epochs: usize,
    /// Minibatches per epoch (4).
    pub minibatches: usize,
    /// Ratio clip (0.2).
    pub clip: f32,
    /// Value clip (0.2); `"none"` for an unclipped value loss.
    #[serde(default, with = "physhsi_profile::optional")]
    pub value_clip: Option<f32>,
    /// Value-loss coefficient (1.0).
    pub value_coef: f32,
    /// Entropy coefficient (0.01).
    pub entropy_coef: f32,
    /// Discount γ (0.99).
    pub gamma: f32,
    /// GAE λ (0.95).
    pub lambda: f32,
    /// Global gradient-norm clip over actor + critic (1.0).
    pub max_grad_norm: f32,
    /// Normalise advantages over the whole rollout (true).
    pub normalize_advantages: bool,
    /// Time-out bootstrapping value (paper default: terminal observation; official: current value).
    pub bootstrap: Bootstrap,
}

/// L2C2 smoothness regularization (spec §7.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct L2c2Config {
    /// On (the paper adopts L2C2).
    pub enabled: bool,
    /// Policy coefficient λ_π = σ_upper·σ_lower/(σ_upper − σ_lower) = 1/9.
    pub policy_coef: f32,
    /// Value coefficient λ_V = 0.1·λ_π.
    pub value_coef: f32,
}

/// Behaviour cloning toward the reference actions an env provides
/// ([`crate::env::Observations::reference_actions`]) as an extra term of PPO's loss, as in
/// demonstration-augmented policy gradients (Rajeswaran et al. 2018, "DAPG"): weight
/// `w_i = weight · max(0, 1 − i / anneal_iterations)` at iteration `i` (constant when
/// `anneal_iterations` is 0). Not in the paper or the release (weight 0 = off).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceActionConfig {
    /// Loss weight (0 = off).
    pub weight: f32,
    /// Iterations over which the weight falls linearly to 0; 0 keeps it constant.
    pub anneal_iterations: usize,
}

impl ReferenceActionConfig {
    /// The weight at iteration `iteration`.
    pub fn weight_at(&self, iteration: usize) -> f32 {
        if self.anneal_iterations == 0 {
            self.weight
        } else {
            self.weight * (1.0 - iteration as f32 / self.anneal_iterations as f32).max(0.0)
        }
    }
}

/// Who optimises the discriminator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DiscOptimizer {
    /// Same minibatch loop and the PPO (adaptive) learning rate, as released.
    Shared,
    /// Its own Adam at `amp.learning_rate`, same minibatch loop.
    Own,
}

/// AMP discriminator (spec §3.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmpConfig {
    /// Objective and matching style reward (paper: BCE / −log(1−D); official: least squares).
    pub objective: DiscObjective,
    /// Gradient-penalty weight w_gp on reference samples (paper 1.0, official 0.5).
    pub grad_penalty: f32,
    /// Hidden widths (paper [512, 256, 256], official [512, 256]).
    pub hidden: Vec<usize>,
    /// Hidden activation (ReLU).
    pub activation: Activation,
    /// Layers after the first start at U(−s, s) weights and zero bias (release: s = 1.0);
    /// `"none"` for PyTorch's default everywhere.
    #[serde(default, with = "physhsi_profile::optional")]
    pub later_layer_init: Option<f32>,
    /// Policy-window replay buffer capacity, 0 = off (release). When on, the discriminator's
    /// policy samples are drawn from the last `replay_capacity` windows (this rollout's included)
    /// instead of the current rollout alone (IsaacGymEnvs AMP: 1 M, ProtoMotions: 200 k).
    pub replay_capacity: usize,
    /// Shared with PPO (release) or its own optimizer.
    pub optimizer: DiscOptimizer,
    /// Learning rate when `optimizer = "own"` (IsaacGymEnvs 5e-5, ProtoMotions and legged_lab
    /// 1e-4).
    pub learning_rate: f32,
    /// `optimizer = "own"`: discriminator steps per iteration, run after the policy update.
    pub updates_per_iteration: usize,
    /// `optimizer = "own"`: policy and reference windows per discriminator step.
    pub batch_size: usize,
    /// Weight of the logit regularization `‖w_out‖²` on the output layer's weights
    /// (IsaacGymEnvs 0.05; 0 in the release).
    pub logit_reg: f32,
    /// L2 weight decay of the trunk (1e-3, release).
    pub weight_decay_trunk: f32,
    /// L2 weight decay of the output layer (0.1, release).
    pub weight_decay_head: f32,
}

/// How the per-step reward is put together.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Composition {
    /// Paper: `r = w_G r_G + w_R r_R + w_S r_S`, `r_G = Σ_task wᵢ·dt·rᵢ`, `r_R = Σ_reg wᵢ·dt·rᵢ`
    /// (without the `dt` when [`RewardConfig::dt_scaled_weights`] is off).
    Paper,
    /// Release: `r = c·r_S + (1 − c)·Σᵢ wᵢ·dt·rᵢ` with `c` the style weight.
    Release,
}

/// Style-weight schedule over iterations (the paper's "small w_S early, gradually increased").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum StyleSchedule {
    /// Always `value`.
    Constant {
        /// The weight.
        value: f32,
    },
    /// `start` until `from`, linear to `end` at `to`, then `end`.
    Ramp {
        /// Initial weight.
        start: f32,
        /// Final weight.
        end: f32,
        /// Iteration where the ramp begins.
        from: usize,
        /// Iteration where it reaches `end`.
        to: usize,
    },
    /// `before` until iteration `at`, then `after` (the release's manual carrybox 0.25 → 0.30).
    Step {
        /// Weight before.
        before: f32,
        /// Weight from `at` on.
        after: f32,
        /// Switch iteration.
        at: usize,
    },
}

impl StyleSchedule {
    /// The style weight at `iteration`.
    pub fn weight(&self, iteration: usize) -> f32 {
        match *self {
            Self::Constant { value } => value,
            Self::Ramp { start, end, from, to } => {
                if iteration <= from {
                    start
                } else if iteration >= to {
                    end
                } else {
                    start + (end - start) * (iteration - from) as f32 / (to - from) as f32
                }
            }
            Self::Step { before, after, at } => {
                if iteration < at {
                    before
                } else {
                    after
                }
            }
        }
    }
}

/// Reward composition and weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardConfig {
    /// Composition (paper / release).
    pub composition: Composition,
    /// w_G (0.7), paper composition only.
    pub task_weight: f32,
    /// w_R (0.7), paper composition only.
    pub regularization_weight: f32,
    /// Paper composition only: multiply every term weight by the policy step dt (0.02 s), as
    /// the legged_gym-style framework the paper's weight tables come from does (the release does
    /// it too, spec §4). Default `true`, the intent: the printed weights are per-second scales.
    /// `false` is the literal reading (weights applied per step as printed); with it the
    /// torque-limit term alone (−0.1 per N·m beyond the soft limit) outweighs the style reward
    /// by two orders of magnitude early in training, every step alive costs reward and the
    /// policy learns to end its episodes (measured on sit_down: episode length 34 → 6.9 steps in
    /// 30 iterations). The release composition always scales by dt.
    pub dt_scaled_weights: bool,
    /// Style weight w_S (paper) or `c` (release) over iterations.
    pub style: StyleSchedule,
    /// Clip the env channel `r_E` at 0 (legged_gym's `only_positive_rewards`, "avoids early
    /// termination problems"; off in the paper and the release).
    pub only_positive: bool,
    /// Added to the env channel on a step that ends the episode by a termination (not a
    /// truncation), in per-step reward units (legged_lab −50 on its scale; 0 in the release).
    pub termination_penalty: f32,
    /// Per-term weights by term name; every term the env declares needs one.
    pub weights: BTreeMap<String, f32>,
}

impl LearnConfig {
    /// The defaults of a profile.
    ///
    /// Style weight: constant 0.3 in both (the paper's w_S; the release's `amp_coef` is 0.3 in
    /// general and a task may override it, e.g. sitdown 0.35). The paper's "small w_S early,
    /// gradually increased" gives no schedule; a ramp from 0.1 measured on sit_down left every
    /// step alive worth less than ending the episode (issue 7, F2), so a ramp is opt-in
    /// (`reward.style.kind = "ramp"`).
    pub fn for_profile(profile: Profile) -> Self {
        let paper = profile == Profile::Paper;
        Self {
            profile,
            seed: 1,
            algorithm: Algorithm::Ppo,
            steps_per_env: 100,
            iterations: 50_000,
            save_every: 500,
            networks: NetworkConfig {
                actor_hidden: vec![512, 256, 256],
                critic_hidden: vec![512, 256, 256],
                activation: Activation::Elu,
                critic: if paper { CriticKind::Dual } else { CriticKind::Single },
                // Release 1.0. The paper gives none; at 1.0 the torque-limit term alone costs
                // ≈ 0.35 per step and a standing policy with the discriminator at chance loses
                // 0.21 per step (dying is optimal, issue 7, F2); at 0.5 it earns +0.10
                // (measured, `tests/tests/reward_at_chance.rs`).
                init_std: if paper { 0.5 } else { 1.0 },
                normalize_obs: false,
            },
            ppo: PpoConfig {
                learning_rate: 1e-3,
                schedule: LrSchedule::Adaptive,
                desired_kl: 0.01,
                lr_min: 1e-5,
                lr_max: 1e-2,
                epochs: 5,
                minibatches: 4,
                clip: 0.2,
                value_clip: Some(0.2),
                value_coef: 1.0,
                entropy_coef: 0.01,
                gamma: 0.99,
                lambda: 0.95,
                max_grad_norm: 1.0,
                normalize_advantages: true,
                bootstrap: if paper { Bootstrap::TerminalObs } else { Bootstrap::CurrentValue },
            },
            l2c2: L2c2Config { enabled: true, policy_coef: 1.0 / 9.0, value_coef: 0.1 / 9.0 },
            reference_actions: ReferenceActionConfig { weight: 0.0, anneal_iterations: 0 },
            amp: AmpConfig {
                objective: if paper { DiscObjective::Bce } else { DiscObjective::LeastSquares },
                grad_penalty: if paper { 1.0 } else { 0.5 },
                hidden: if paper { vec![512, 256, 256] } else { vec![512, 256] },
                activation: Activation::Relu,
                // The release's U(−1, 1) on its [512, 256] net gives logits of order 10; on the
                // paper's deeper [512, 256, 256] it gives ≈ 10² (issue 7, F6), so the paper
                // profile starts from PyTorch's default everywhere.
                later_layer_init: if paper { None } else { Some(1.0) },
                replay_capacity: 0,
                optimizer: DiscOptimizer::Shared,
                learning_rate: 1e-4,
                updates_per_iteration: 20,
                batch_size: 4096,
                logit_reg: 0.0,
                weight_decay_trunk: 1e-3,
                weight_decay_head: 0.1,
            },
            reward: RewardConfig {
                composition: if paper { Composition::Paper } else { Composition::Release },
                task_weight: 0.7,
                regularization_weight: 0.7,
                dt_scaled_weights: true,
                style: StyleSchedule::Constant { value: 0.3 },
                only_positive: false,
                termination_penalty: 0.0,
                weights: BTreeMap::new(),
            },
            off_policy: OffPolicyConfig::default(),
        }
    }

    /// Parses a config this framework wrote (a checkpoint's), completed with its profile's
    /// defaults for keys it lacks ([`physhsi_profile::layering::fill_missing`]); every key is
    /// then checked by deserialization. `source_name` names the file in errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, LearnError> {
        let parse_err =
            |message: String| LearnError::ConfigParse { source_name: source_name.to_string(), message };
        let mut stored: toml::Table = toml::from_str(text).map_err(|e| parse_err(e.to_string()))?;
        let profile = match stored.get("profile") {
            None => Profile::Paper,
            Some(v) => v
                .clone()
                .try_into::<Profile>()
                .map_err(|_| parse_err(format!("`profile` = {v}: expected \"paper\" or \"official\"")))?,
        };
        let defaults =
            toml::Table::try_from(Self::for_profile(profile)).map_err(|e| parse_err(e.to_string()))?;
        physhsi_profile::layering::fill_missing(&mut stored, &defaults);
        let cfg: Self =
            toml::Value::Table(stored).try_into().map_err(|e: toml::de::Error| parse_err(e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The effective configuration as TOML (every value, defaults included).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# config not representable as TOML: {e}"))
    }

    /// Checks ranges and consistency.
    pub fn validate(&self) -> Result<(), LearnError> {
        let p = &self.ppo;
        let pos = |field: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(LearnError::config(field, v, "expected a positive finite number"))
            }
        };
        if self.steps_per_env == 0 {
            return Err(LearnError::config("steps_per_env", 0, "expected at least 1"));
        }
        if p.epochs == 0 || p.minibatches == 0 {
            return Err(LearnError::config(
                "ppo.epochs / ppo.minibatches",
                format!("{} / {}", p.epochs, p.minibatches),
                "expected at least 1 each",
            ));
        }
        pos("ppo.learning_rate", p.learning_rate)?;
        pos("ppo.desired_kl", p.desired_kl)?;
        pos("networks.init_std", self.networks.init_std)?;
        if !(0.0..=1.0).contains(&p.gamma) || !(0.0..=1.0).contains(&p.lambda) {
            return Err(LearnError::config(
                "ppo.gamma / ppo.lambda",
                format!("{} / {}", p.gamma, p.lambda),
                "expected values in [0, 1]",
            ));
        }
        if !(p.lr_min > 0.0 && p.lr_min <= p.lr_max) {
            return Err(LearnError::config("ppo.lr_min", p.lr_min, "expected 0 < lr_min ≤ lr_max"));
        }
        if let StyleSchedule::Ramp { from, to, .. } = self.reward.style
            && to <= from
        {
            return Err(LearnError::config("reward.style.to", to, "expected `to` > `from`"));
        }
        if self.reward.composition == Composition::Release && !self.reward.dt_scaled_weights {
            return Err(LearnError::config(
                "reward.dt_scaled_weights",
                false,
                "the release composition always scales weights by dt; use composition = \"paper\" for literal weights",
            ));
        }
        let w = self.reference_actions.weight;
        if !(w >= 0.0 && w.is_finite()) {
            return Err(LearnError::config("reference_actions.weight", w, "expected a finite number ≥ 0"));
        }
        if w > 0.0 && self.algorithm == Algorithm::OffPolicy {
            return Err(LearnError::config(
                "reference_actions.weight",
                w,
                "behaviour cloning is a term of PPO's loss; expected 0 with algorithm = \"off_policy\"",
            ));
        }
        let a = &self.amp;
        if a.grad_penalty < 0.0 {
            return Err(LearnError::config("amp.grad_penalty", a.grad_penalty, "expected ≥ 0"));
        }
        if !(a.logit_reg >= 0.0 && a.logit_reg.is_finite()) {
            return Err(LearnError::config("amp.logit_reg", a.logit_reg, "expected a finite number ≥ 0"));
        }
        if a.optimizer == DiscOptimizer::Own || self.algorithm == Algorithm::OffPolicy {
            pos("amp.learning_rate", a.learning_rate)?;
            if a.batch_size == 0 {
                return Err(LearnError::config("amp.batch_size", 0, "expected at least 1"));
            }
        }
        if !self.reward.termination_penalty.is_finite() {
            return Err(LearnError::config(
                "reward.termination_penalty",
                self.reward.termination_penalty,
                "expected a finite number",
            ));
        }
        self.off_policy.validate()
    }
}

impl Default for LearnConfig {
    fn default() -> Self {
        Self::for_profile(Profile::Paper)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn official_profile_switches_the_disagreeing_keys() {
        let c =
            LearnConfig::from_toml_str("profile = \"official\"\n[ppo]\nepochs = 3\n", "test.toml").unwrap();
        assert_eq!(c.amp.objective, DiscObjective::LeastSquares);
        assert_eq!(c.amp.grad_penalty, 0.5);
        assert_eq!(c.amp.hidden, vec![512, 256]);
        assert_eq!(c.networks.critic, CriticKind::Single);
        assert_eq!(c.reward.composition, Composition::Release);
        assert_eq!(c.ppo.epochs, 3);
        assert_eq!(c.ppo.minibatches, 4);
        let p = LearnConfig::default();
        assert_eq!(
            (p.amp.objective, p.amp.grad_penalty, p.networks.critic),
            (DiscObjective::Bce, 1.0, CriticKind::Dual)
        );
    }

    #[test]
    fn printed_config_parses_back_to_itself() {
        for profile in [Profile::Paper, Profile::Official] {
            let mut c = LearnConfig::for_profile(profile);
            assert_eq!(LearnConfig::from_toml_str(&c.to_toml(), "printed").unwrap(), c);
            // A schedule of another kind than the profile's default replaces it whole.
            c.reward.style = if profile == Profile::Paper {
                StyleSchedule::Constant { value: 0.5 }
            } else {
                StyleSchedule::Step { before: 0.25, after: 0.3, at: 7 }
            };
            assert_eq!(LearnConfig::from_toml_str(&c.to_toml(), "printed").unwrap(), c);
        }
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_field() {
        let e = LearnConfig::from_toml_str("[ppo]\nepoch = 3\n", "my.toml").unwrap_err().to_string();
        assert!(e.contains("my.toml") && e.contains("epoch"), "{e}");
        let e =
            LearnConfig::from_toml_str("[ppo]\nlearning_rate = -1.0\n", "my.toml").unwrap_err().to_string();
        assert!(e.contains("ppo.learning_rate"), "{e}");
        let e = LearnConfig::from_toml_str("profile = \"fast\"\n", "my.toml").unwrap_err().to_string();
        assert!(e.contains("profile"), "{e}");
        let literal = "profile = \"official\"\n[reward]\ndt_scaled_weights = false\n";
        let e = LearnConfig::from_toml_str(literal, "my.toml").unwrap_err().to_string();
        assert!(e.contains("reward.dt_scaled_weights"), "{e}");
    }

    #[test]
    fn schedules_give_their_documented_weights() {
        let ramp = StyleSchedule::Ramp { start: 0.1, end: 0.3, from: 10, to: 20 };
        assert_eq!(ramp.weight(0), 0.1);
        assert!((ramp.weight(15) - 0.2).abs() < 1e-6);
        assert_eq!(ramp.weight(25), 0.3);
        let step = StyleSchedule::Step { before: 0.25, after: 0.3, at: 5 };
        assert_eq!((step.weight(4), step.weight(5)), (0.25, 0.3));
    }
}
