//! Settings of the off-policy learner (`[learn.off_policy]`).
//!
//! Defaults follow FastTD3 (spec `learning_at_small_scale.md`: clipped double-Q, C51 critics,
//! n-step returns, per-env exploration σ drawn in [σ_min, σ_max]) with the batch and the widths
//! shrunk to what a 2-core update affords; each is a key to measure, not a recommendation.

use serde::{Deserialize, Serialize};

use crate::activation::Activation;
use crate::error::LearnError;

/// The critic's value representation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CriticHead {
    /// One scalar Q value per critic, squared TD error (TD3).
    Scalar,
    /// A categorical return distribution on `atoms` evenly spaced values in `[v_min, v_max]`,
    /// cross-entropy to the projected target distribution (C51, as FastTD3).
    Distributional {
        /// Number of atoms (FastTD3 101).
        atoms: usize,
        /// Lowest representable return.
        v_min: f32,
        /// Highest representable return.
        v_max: f32,
    },
}

/// How the twin critics' targets are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TwinTarget {
    /// Clipped double-Q: the smaller of the two target values (TD3, FastTD3's default).
    Min,
    /// Their mean.
    Mean,
}

/// Off-policy learner settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffPolicyConfig {
    /// Actor hidden widths.
    pub actor_hidden: Vec<usize>,
    /// Critic hidden widths (each of the two critics).
    pub critic_hidden: Vec<usize>,
    /// Hidden activation of actor and critics.
    pub activation: Activation,
    /// Value representation.
    pub head: CriticHead,
    /// Target combination of the twin critics.
    pub twin_target: TwinTarget,
    /// Discount γ.
    pub gamma: f32,
    /// Steps of the n-step return.
    pub n_step: usize,
    /// Polyak factor of the target networks: θ' ← (1 − τ)θ' + τθ after every critic step.
    pub tau: f32,
    /// Transitions per gradient step.
    pub batch_size: usize,
    /// Gradient steps of the critics per vector step of the envs.
    pub updates_per_step: f32,
    /// One actor (and target) update every this many critic steps (TD3's delay).
    pub policy_delay: usize,
    /// Actor learning rate.
    pub actor_lr: f32,
    /// Weight λ of `λ·mean(y²)` added to the actor loss: pulls the squashed action toward 0
    /// (the default pose) where the critics do not argue otherwise, against the actor running
    /// to the range ends on an untrained critic (0: off, TD3's objective).
    pub action_penalty: f32,
    /// Critic learning rate.
    pub critic_lr: f32,
    /// Global gradient-norm clip per network; 0 turns it off.
    pub max_grad_norm: f32,
    /// Target policy smoothing: σ of the noise on the target action, in units of the squashed
    /// action (output range [−1, 1]).
    pub target_noise: f32,
    /// That noise is clipped to ± this.
    pub target_noise_clip: f32,
    /// Per-env exploration σ (squashed units), drawn uniformly in `[min, max]` at every reset.
    /// FastTD3 draws in [0.001, 0.4] of an action range of ±0.25–0.5 rad about the default
    /// pose; the G1's squashed range here is its whole joint range (±1.5–3 rad), so the same
    /// noise in radians is about 5× smaller in squashed units.
    pub exploration_std: [f32; 2],
    /// The squashed actor covers the env's action bounds clipped to ± this (action units; for
    /// the G1, 4 = 1 rad about the default pose); 0 keeps the env's whole bounds.
    pub action_limit: f32,
    /// Memory for the replay buffer in MiB; its capacity in transitions follows from the
    /// observation, action and window widths.
    pub buffer_mib: usize,
    /// Vector steps collected before the first gradient step.
    pub learning_starts: usize,
    /// Running-mean/variance normalization of the observations fed to the networks.
    pub normalize_obs: bool,
    /// Discriminator steps per vector step of the envs (reference windows against replayed
    /// policy windows, `amp.batch_size` each, at `amp.learning_rate`).
    pub disc_updates_per_step: f32,
    /// Save the replay buffer beside each checkpoint (`replay.bin`) so a resume is bit-exact.
    pub save_buffer: bool,
}

impl Default for OffPolicyConfig {
    fn default() -> Self {
        Self {
            actor_hidden: vec![256, 256],
            critic_hidden: vec![512, 256],
            activation: Activation::Relu,
            head: CriticHead::Distributional { atoms: 51, v_min: -10.0, v_max: 40.0 },
            twin_target: TwinTarget::Min,
            gamma: 0.99,
            n_step: 3,
            tau: 0.05,
            batch_size: 1024,
            updates_per_step: 1.0,
            policy_delay: 2,
            actor_lr: 3e-4,
            action_penalty: 0.0,
            critic_lr: 3e-4,
            max_grad_norm: 0.0,
            target_noise: 0.2,
            target_noise_clip: 0.5,
            exploration_std: [0.01, 0.08],
            action_limit: 0.0,
            buffer_mib: 4096,
            learning_starts: 100,
            normalize_obs: true,
            disc_updates_per_step: 0.25,
            save_buffer: true,
        }
    }
}

impl OffPolicyConfig {
    /// Checks ranges; the error names the key.
    pub fn validate(&self) -> Result<(), LearnError> {
        let key = |k: &str| format!("off_policy.{k}");
        let positive = |k: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(LearnError::config(&key(k), v, "expected a positive finite number"))
            }
        };
        positive("actor_lr", self.actor_lr)?;
        positive("critic_lr", self.critic_lr)?;
        positive("updates_per_step", self.updates_per_step)?;
        if !(self.action_penalty >= 0.0 && self.action_penalty.is_finite()) {
            return Err(LearnError::config(
                &key("action_penalty"),
                self.action_penalty,
                "expected a finite number ≥ 0",
            ));
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return Err(LearnError::config(&key("tau"), self.tau, "expected 0 < tau ≤ 1"));
        }
        if !(0.0..1.0).contains(&self.gamma) {
            return Err(LearnError::config(&key("gamma"), self.gamma, "expected 0 ≤ gamma < 1"));
        }
        for (k, v) in
            [("n_step", self.n_step), ("batch_size", self.batch_size), ("policy_delay", self.policy_delay)]
        {
            if v == 0 {
                return Err(LearnError::config(&key(k), v, "expected at least 1"));
            }
        }
        let [lo, hi] = self.exploration_std;
        if !(lo >= 0.0 && hi >= lo && hi.is_finite()) {
            return Err(LearnError::config(
                &key("exploration_std"),
                format!("[{lo}, {hi}]"),
                "expected 0 ≤ min ≤ max",
            ));
        }
        if !(self.disc_updates_per_step >= 0.0 && self.disc_updates_per_step.is_finite()) {
            return Err(LearnError::config(
                &key("disc_updates_per_step"),
                self.disc_updates_per_step,
                "expected ≥ 0",
            ));
        }
        if let CriticHead::Distributional { atoms, v_min, v_max } = self.head
            && (atoms < 2 || v_max <= v_min || !v_min.is_finite() || !v_max.is_finite())
        {
            return Err(LearnError::config(
                &key("head"),
                format!("atoms {atoms}, [{v_min}, {v_max}]"),
                "expected at least 2 atoms and v_min < v_max, both finite",
            ));
        }
        if !(self.action_limit >= 0.0 && self.action_limit.is_finite()) {
            return Err(LearnError::config(
                &key("action_limit"),
                self.action_limit,
                "expected a finite number ≥ 0",
            ));
        }
        if self.buffer_mib == 0 {
            return Err(LearnError::config(&key("buffer_mib"), 0, "expected at least 1 MiB"));
        }
        Ok(())
    }
}
