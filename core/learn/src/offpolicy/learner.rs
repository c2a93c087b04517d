//! The off-policy networks and their updates: a deterministic squashed actor `y = tanh(μ(o))`
//! (actions `a = c + h·y` on the env's action range), twin critics on `(s, y)` with target
//! copies, and the TD3 steps — critic regression to the n-step target with target-policy
//! smoothing and clipped double-Q, a delayed actor step on `−mean Q(s, π(o))`, Polyak targets.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::adam::{Adam, clip_grad_norm};
use crate::discriminator::Discriminator;
use crate::error::LearnError;
use crate::linalg::Matrix;
use crate::mlp::{Init, Mlp, MlpSpec};

use super::config::OffPolicyConfig;
use super::critic::{TwinCritic, ValueHead, concat_cols, polyak};

/// One training batch, every observation already normalized.
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// Actor observations `o_t`.
    pub actor_obs: Matrix,
    /// Critic observations `s_t`.
    pub critic_obs: Matrix,
    /// Squashed actions `y_t` taken.
    pub actions: Matrix,
    /// n-step returns `Σ_k γ^k r_{t+k}`.
    pub returns: Vec<f32>,
    /// Bootstrap discounts `γ^m`, 0 where the episode terminated.
    pub discounts: Vec<f32>,
    /// Actor observations of the bootstrap state.
    pub next_actor_obs: Matrix,
    /// Critic observations of the bootstrap state.
    pub next_critic_obs: Matrix,
}

/// Optimizer states of the off-policy learner.
#[derive(Clone, Debug, PartialEq)]
pub struct OffPolicyOptimizers {
    /// Actor.
    pub actor: Adam,
    /// The two critics.
    pub critics: [Adam; 2],
    /// Discriminator trunk.
    pub disc_trunk: Adam,
    /// Discriminator output layer.
    pub disc_head: Adam,
}

/// Statistics of one critic step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CriticStats {
    /// Mean loss of the two critics.
    pub loss: f64,
    /// Mean Q of the first critic on the batch.
    pub q_mean: f64,
}

/// Actor, critics, discriminator and optimizers.
#[derive(Clone, Debug, PartialEq)]
pub struct OffPolicyLearner {
    /// Actor μ: actor observation → pre-squash action.
    pub actor: Mlp,
    /// Target actor.
    pub actor_target: Mlp,
    /// Twin critics with targets.
    pub critics: TwinCritic,
    /// The critics' value head.
    pub head: ValueHead,
    /// Discriminator, if AMP is on.
    pub disc: Option<Discriminator>,
    /// Optimizers.
    pub opt: OffPolicyOptimizers,
    /// Critic steps taken (drives the actor's delay).
    pub critic_steps: u64,
}

impl OffPolicyLearner {
    /// Fresh networks for the given widths (actor first, then the two critics, from `rng`).
    pub fn new(
        cfg: &OffPolicyConfig,
        actor_dim: usize,
        critic_dim: usize,
        action_dim: usize,
        disc: Option<Discriminator>,
        disc_weight_decay: (f32, f32),
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let head = ValueHead::new(&cfg.head);
        // The output layer starts near zero (U(±3e-3), DDPG's init), so the untrained actor
        // holds action 0 — the default pose — instead of a random posture across the joints'
        // whole range.
        let last = cfg.actor_hidden.len();
        let actor = Mlp::with_init(
            MlpSpec {
                input: actor_dim,
                hidden: cfg.actor_hidden.clone(),
                output: action_dim,
                activation: cfg.activation,
            },
            rng,
            |i| if i == last { Init::Uniform(3e-3) } else { Init::TorchDefault },
        );
        let critic_spec = MlpSpec {
            input: critic_dim + action_dim,
            hidden: cfg.critic_hidden.clone(),
            output: head.outputs(),
            activation: cfg.activation,
        };
        let q1 = Mlp::new(critic_spec.clone(), rng);
        let q2 = Mlp::new(critic_spec, rng);
        let head_len = disc.as_ref().map_or(0, |d| d.net.head_range().len());
        let disc_len = disc.as_ref().map_or(0, |d| d.net.num_params());
        let opt = OffPolicyOptimizers {
            actor: Adam::new(actor.num_params(), 0.0),
            critics: [Adam::new(q1.num_params(), 0.0), Adam::new(q2.num_params(), 0.0)],
            disc_trunk: Adam::new(disc_len - head_len, disc_weight_decay.0),
            disc_head: Adam::new(head_len, disc_weight_decay.1),
        };
        Self {
            actor_target: actor.clone(),
            actor,
            critics: TwinCritic::new(q1, q2),
            head,
            disc,
            opt,
            critic_steps: 0,
        }
    }

    /// Squashed deterministic actions `tanh(μ(o))` of normalized actor observations.
    pub fn act(&self, actor_obs: &Matrix) -> Result<Matrix, LearnError> {
        let mut y = self.actor.predict(actor_obs)?;
        y.data.iter_mut().for_each(|v| *v = v.tanh());
        Ok(y)
    }

    /// One critic step on `b`; the targets come from the target actor (with clipped Gaussian
    /// smoothing noise) and the target critics. Returns `None` when a loss or gradient was not
    /// finite (the step is skipped).
    pub fn critic_step(
        &mut self,
        cfg: &OffPolicyConfig,
        b: &Batch,
        rng: &mut ChaCha8Rng,
    ) -> Result<Option<CriticStats>, LearnError> {
        let mut next_y = self.actor_target.predict(&b.next_actor_obs)?;
        for v in &mut next_y.data {
            let e: f32 = rng.sample(StandardNormal);
            let noise = (cfg.target_noise * e).clamp(-cfg.target_noise_clip, cfg.target_noise_clip);
            *v = (v.tanh() + noise).clamp(-1.0, 1.0);
        }
        let next_in = concat_cols(&b.next_critic_obs, &next_y)?;
        let t1 = self.critics.target[0].predict(&next_in)?;
        let t2 = self.critics.target[1].predict(&next_in)?;
        let target = self.head.target([&t1, &t2], &b.returns, &b.discounts, cfg.twin_target);
        let input = concat_cols(&b.critic_obs, &b.actions)?;
        let mut grads = Vec::with_capacity(2);
        let mut loss = 0.0;
        let mut q_mean = 0.0;
        for (k, q) in self.critics.online.iter().enumerate() {
            let cache = q.forward(input.clone())?;
            let (l, g_out) = self.head.loss(cache.output(), &target);
            if k == 0 {
                let v = self.head.values(cache.output());
                q_mean = v.iter().map(|x| *x as f64).sum::<f64>() / v.len().max(1) as f64;
            }
            let mut g = vec![0.0f32; q.num_params()];
            q.backward(&cache, &g_out, &mut g, false)?;
            loss += 0.5 * l;
            grads.push(g);
        }
        if !loss.is_finite() || grads.iter().flatten().any(|g| !g.is_finite()) {
            return Ok(None);
        }
        for ((q, opt), g) in self.critics.online.iter_mut().zip(&mut self.opt.critics).zip(&mut grads) {
            if cfg.max_grad_norm > 0.0 {
                clip_grad_norm(&mut [g.as_mut_slice()], cfg.max_grad_norm);
            }
            opt.step(q.params_mut(), g, cfg.critic_lr);
        }
        self.critics.polyak(cfg.tau);
        self.critic_steps += 1;
        Ok(Some(CriticStats { loss, q_mean }))
    }

    /// One actor step on `−mean Q(s, tanh(μ(o))) + λ·mean(y²)` (the mean of the two critics,
    /// λ = `action_penalty`), then the target actor's Polyak step. Returns the loss, `None` when it was not finite.
    pub fn actor_step(&mut self, cfg: &OffPolicyConfig, b: &Batch) -> Result<Option<f64>, LearnError> {
        let cache = self.actor.forward(b.actor_obs.clone())?;
        let mut y = cache.output().clone();
        y.data.iter_mut().for_each(|v| *v = v.tanh());
        let input = concat_cols(&b.critic_obs, &y)?;
        let na = y.cols;
        let skip = b.critic_obs.cols;
        let mut d_y = Matrix::zeros(y.rows, na);
        let mut loss = 0.0f64;
        for q in &self.critics.online {
            let c = q.forward(input.clone())?;
            let v = self.head.values(c.output());
            loss -= 0.5 * v.iter().map(|x| *x as f64).sum::<f64>() / v.len().max(1) as f64;
            let g_out = self.head.neg_value_grad(c.output(), 0.5);
            let mut scratch = vec![0.0f32; q.num_params()];
            let d_in = q.backward(&c, &g_out, &mut scratch, true)?.expect("input gradient requested");
            for i in 0..y.rows {
                let src = &d_in.row(i)[skip..skip + na];
                d_y.row_mut(i).iter_mut().zip(src).for_each(|(d, s)| *d += s);
            }
        }
        if cfg.action_penalty > 0.0 {
            let k = cfg.action_penalty / y.data.len().max(1) as f32;
            loss += y.data.iter().map(|v| (k * v * v) as f64).sum::<f64>();
            d_y.data.iter_mut().zip(&y.data).for_each(|(d, v)| *d += 2.0 * k * v);
        }
        // Through the squash: ∂y/∂μ = 1 − y².
        d_y.data.iter_mut().zip(&y.data).for_each(|(d, y)| *d *= 1.0 - y * y);
        let mut g = vec![0.0f32; self.actor.num_params()];
        self.actor.backward(&cache, &d_y, &mut g, false)?;
        if !loss.is_finite() || g.iter().any(|v| !v.is_finite()) {
            return Ok(None);
        }
        if cfg.max_grad_norm > 0.0 {
            clip_grad_norm(&mut [g.as_mut_slice()], cfg.max_grad_norm);
        }
        self.opt.actor.step(self.actor.params_mut(), &g, cfg.actor_lr);
        polyak(&mut self.actor_target, &self.actor, cfg.tau);
        Ok(Some(loss))
    }
}
