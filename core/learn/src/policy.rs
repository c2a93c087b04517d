//! The actor-critic: a Gaussian policy with a state-independent standard deviation (a raw std
//! parameter, as released) and a value network with one head (single critic) or two (dual
//! critic: task + regularization return, style return). The critic reads its own observation
//! group (asymmetric actor-critic).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::config::{CriticKind, NetworkConfig};
use crate::error::LearnError;
use crate::linalg::Matrix;
use crate::losses::gaussian_log_prob;
use crate::mlp::{Mlp, MlpSpec};

/// Smallest standard deviation the policy uses (guards against a std driven to ≤ 0).
pub const MIN_STD: f32 = 1e-4;

/// Actor, action standard deviation and critic.
#[derive(Clone, Debug, PartialEq)]
pub struct ActorCritic {
    /// Actor MLP: actor observation → action mean.
    pub actor: Mlp,
    /// Raw standard deviation per action dimension.
    pub std: Vec<f32>,
    /// Critic MLP: critic observation → one value per head.
    pub critic: Mlp,
}

/// Actions drawn for a batch, with what PPO needs about them.
#[derive(Clone, Debug)]
pub struct SampledActions {
    /// Sampled actions, `N × A`.
    pub actions: Matrix,
    /// Policy means, `N × A`.
    pub means: Matrix,
    /// Log-probabilities, `N`.
    pub log_probs: Vec<f32>,
}

impl ActorCritic {
    /// Fresh networks (actor first, then critic, both from `rng`).
    pub fn new(
        cfg: &NetworkConfig,
        actor_dim: usize,
        critic_dim: usize,
        action_dim: usize,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let actor = Mlp::new(
            MlpSpec {
                input: actor_dim,
                hidden: cfg.actor_hidden.clone(),
                output: action_dim,
                activation: cfg.activation,
            },
            rng,
        );
        let heads = match cfg.critic {
            CriticKind::Single => 1,
            CriticKind::Dual => 2,
        };
        let critic = Mlp::new(
            MlpSpec {
                input: critic_dim,
                hidden: cfg.critic_hidden.clone(),
                output: heads,
                activation: cfg.activation,
            },
            rng,
        );
        Self { actor, std: vec![cfg.init_std; action_dim], critic }
    }

    /// Number of value heads.
    pub fn heads(&self) -> usize {
        self.critic.spec().output
    }

    /// The standard deviations actually used (raw std, floored at [`MIN_STD`]).
    pub fn effective_std(&self) -> Vec<f32> {
        self.std.iter().map(|s| s.max(MIN_STD)).collect()
    }

    /// Deterministic actions (the mean), for evaluation and deployment.
    pub fn act_deterministic(&self, actor_obs: &Matrix) -> Result<Matrix, LearnError> {
        self.actor.predict(actor_obs)
    }

    /// Samples `a = μ + σ·ε`, ε ~ N(0, I) drawn row by row from `rng`.
    pub fn sample(&self, actor_obs: &Matrix, rng: &mut ChaCha8Rng) -> Result<SampledActions, LearnError> {
        let means = self.actor.predict(actor_obs)?;
        let std = self.effective_std();
        let na = std.len();
        let mut actions = means.clone();
        let mut log_probs = Vec::with_capacity(means.rows);
        for i in 0..means.rows {
            let row = actions.row_mut(i);
            for (a, s) in row.iter_mut().zip(&std) {
                let e: f32 = rng.sample(StandardNormal);
                *a += s * e;
            }
            log_probs.push(gaussian_log_prob(&means.data[i * na..(i + 1) * na], &std, row));
        }
        Ok(SampledActions { actions, means, log_probs })
    }

    /// Values `N × heads` of critic observations.
    pub fn values(&self, critic_obs: &Matrix) -> Result<Matrix, LearnError> {
        self.critic.predict(critic_obs)
    }
}
