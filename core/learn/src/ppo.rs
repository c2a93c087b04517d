//! The PPO update (with the AMP discriminator in the same minibatch loop, as released):
//! clipped surrogate, clipped value loss, entropy bonus, L2C2 smoothness, KL-adaptive learning
//! rate, global gradient clipping over actor + critic, Adam.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::adam::{Adam, clip_grad_norm};
use crate::config::{DiscOptimizer, LearnConfig, LrSchedule};
use crate::discriminator::{DiscStats, Discriminator, ReplayBuffer};
use crate::env::{ExpertSource, ReferenceActions};
use crate::error::LearnError;
use crate::linalg::Matrix;
use crate::losses::{
    PolicyLossInput, gaussian_kl, policy_loss, reference_action_loss, smoothness_loss, value_loss,
};
use crate::mlp::Mlp;
use crate::policy::{ActorCritic, MIN_STD};

/// One rollout prepared for the update, stored step-major (`row = t·N + env`).
#[derive(Clone, Debug, Default)]
pub struct RolloutBatch {
    /// Envs per step `N`.
    pub num_envs: usize,
    /// Actor observations of steps `0..=T` (`(T+1)·N` rows; row `i + N` is the next of `i`).
    pub actor_obs: Matrix,
    /// Critic observations of steps `0..=T` (`(T+1)·N` rows).
    pub critic_obs: Matrix,
    /// `1 − done` per sample (`T·N`).
    pub not_done: Vec<f32>,
    /// Actions (`T·N × A`).
    pub actions: Matrix,
    /// Rollout policy means (`T·N × A`).
    pub means: Matrix,
    /// Rollout policy std (`A`).
    pub std: Vec<f32>,
    /// Rollout log-probabilities (`T·N`).
    pub log_probs: Vec<f32>,
    /// Rollout values (`T·N × heads`).
    pub values: Matrix,
    /// Returns per head (`T·N × heads`).
    pub returns: Matrix,
    /// Combined advantages (`T·N`).
    pub advantages: Vec<f32>,
    /// Policy AMP windows (`T·N × amp_dim`), if AMP is on.
    pub amp: Option<Matrix>,
    /// Per sample: the window shows the policy's own behaviour ([`crate::env::StepOut::amp_valid`]).
    pub amp_valid: Vec<bool>,
    /// Reference actions per sample (`T·N` rows, [`crate::env::Observations::reference_actions`])
    /// for behaviour cloning, when its weight is on in this iteration.
    pub reference: Option<ReferenceActions>,
    /// The behaviour-cloning weight of this iteration
    /// ([`crate::config::ReferenceActionConfig::weight_at`]).
    pub reference_weight: f32,
}

impl RolloutBatch {
    /// Number of samples `T·N`.
    pub fn len(&self) -> usize {
        self.log_probs.len()
    }

    /// `true` when empty.
    pub fn is_empty(&self) -> bool {
        self.log_probs.is_empty()
    }
}

/// Optimizer states (one Adam per parameter group).
#[derive(Clone, Debug, PartialEq)]
pub struct Optimizers {
    /// Actor weights.
    pub actor: Adam,
    /// Action std.
    pub std: Adam,
    /// Critic weights.
    pub critic: Adam,
    /// Discriminator trunk (weight decay `amp.weight_decay_trunk`).
    pub disc_trunk: Adam,
    /// Discriminator output layer (weight decay `amp.weight_decay_head`).
    pub disc_head: Adam,
}

/// Mean statistics of one update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateStats {
    /// Clipped surrogate loss.
    pub surrogate: f64,
    /// Value loss.
    pub value: f64,
    /// Policy entropy.
    pub entropy: f64,
    /// L2C2 policy term.
    pub l2c2_policy: f64,
    /// L2C2 value term.
    pub l2c2_value: f64,
    /// Mean KL(old ‖ new) measured before each minibatch step.
    pub kl: f64,
    /// Gradient norm before clipping.
    pub grad_norm: f64,
    /// Discriminator statistics (zero without AMP).
    pub disc: DiscStats,
    /// Minibatch steps skipped because a loss or gradient was not finite.
    pub skipped_steps: u64,
    /// Wall seconds spent on the discriminator (expert sampling, loss, penalty, its step).
    pub disc_seconds: f64,
    /// Mean squared difference between the policy mean and the reference actions over the
    /// labelled samples, per action dimension (NaN when behaviour cloning is off or no sample
    /// carries a label).
    pub reference_action_mse: f64,
}

/// Networks, optimizer states and learning rate: everything the update changes.
#[derive(Clone, Debug, PartialEq)]
pub struct Learner {
    /// Actor-critic.
    pub ac: ActorCritic,
    /// Discriminator, if AMP is on.
    pub disc: Option<Discriminator>,
    /// Optimizer states.
    pub opt: Optimizers,
    /// Current (adaptive) learning rate.
    pub lr: f32,
}

impl Learner {
    /// A learner around fresh networks.
    pub fn new(cfg: &LearnConfig, ac: ActorCritic, disc: Option<Discriminator>) -> Self {
        let head = disc.as_ref().map(|d| d.net.head_range()).unwrap_or(0..0);
        let opt = Optimizers {
            actor: Adam::new(ac.actor.num_params(), 0.0),
            std: Adam::new(ac.std.len(), 0.0),
            critic: Adam::new(ac.critic.num_params(), 0.0),
            disc_trunk: Adam::new(head.start, cfg.amp.weight_decay_trunk),
            disc_head: Adam::new(head.len(), cfg.amp.weight_decay_head),
        };
        Self { ac, disc, opt, lr: cfg.ppo.learning_rate }
    }

    /// One PPO update: `epochs × minibatches` steps over a random permutation of the batch.
    /// Expert windows are drawn fresh for every minibatch.
    pub fn update<'s>(
        &mut self,
        cfg: &LearnConfig,
        batch: &RolloutBatch,
        mut expert: Option<&mut (dyn ExpertSource + 's)>,
        replay: Option<&ReplayBuffer>,
        rng: &mut ChaCha8Rng,
    ) -> Result<UpdateStats, LearnError> {
        let total = batch.len();
        let mb = total / cfg.ppo.minibatches;
        if mb == 0 {
            return Err(LearnError::config(
                "ppo.minibatches",
                cfg.ppo.minibatches,
                &format!("expected at most the {total} samples of a rollout"),
            ));
        }
        let mut sum = UpdateStats::default();
        let mut steps = 0u64;
        let mut mse = (0.0f64, 0u64);
        for _ in 0..cfg.ppo.epochs {
            let mut perm: Vec<usize> = (0..total).collect();
            for i in (1..total).rev() {
                perm.swap(i, rng.random_range(0..=i));
            }
            for chunk in perm.chunks_exact(mb) {
                let s = self.minibatch_step(cfg, batch, chunk, &mut expert, replay, rng)?;
                steps += 1;
                sum.surrogate += s.surrogate;
                sum.value += s.value;
                sum.entropy += s.entropy;
                sum.l2c2_policy += s.l2c2_policy;
                sum.l2c2_value += s.l2c2_value;
                sum.kl += s.kl;
                sum.grad_norm += s.grad_norm;
                sum.disc.add(&s.disc);
                sum.skipped_steps += s.skipped_steps;
                sum.disc_seconds += s.disc_seconds;
                if s.reference_action_mse.is_finite() {
                    mse = (mse.0 + s.reference_action_mse, mse.1 + 1);
                }
            }
        }
        let k = steps.max(1) as f64;
        let mut d = sum.disc.scaled(1.0 / k);
        if cfg.amp.optimizer == DiscOptimizer::Own {
            let td = std::time::Instant::now();
            let (own, skipped) = self.own_discriminator_updates(cfg, batch, &mut expert, replay, rng)?;
            d = own;
            sum.skipped_steps += skipped;
            sum.disc_seconds += td.elapsed().as_secs_f64();
        }
        Ok(UpdateStats {
            surrogate: sum.surrogate / k,
            value: sum.value / k,
            entropy: sum.entropy / k,
            l2c2_policy: sum.l2c2_policy / k,
            l2c2_value: sum.l2c2_value / k,
            kl: sum.kl / k,
            grad_norm: sum.grad_norm / k,
            disc: d,
            skipped_steps: sum.skipped_steps,
            disc_seconds: sum.disc_seconds,
            reference_action_mse: if mse.1 > 0 { mse.0 / mse.1 as f64 } else { f64::NAN },
        })
    }

    fn minibatch_step<'s>(
        &mut self,
        cfg: &LearnConfig,
        b: &RolloutBatch,
        idx: &[usize],
        expert: &mut Option<&mut (dyn ExpertSource + 's)>,
        replay: Option<&ReplayBuffer>,
        rng: &mut ChaCha8Rng,
    ) -> Result<UpdateStats, LearnError> {
        let u: Vec<f32> = idx.iter().map(|&i| rng.random_range(-1.0f32..1.0) * b.not_done[i]).collect();
        let next_idx: Vec<usize> = idx.iter().map(|&i| i + b.num_envs).collect();
        let td = std::time::Instant::now();
        let disc_windows = self.shared_disc_windows(cfg, b, idx, expert, replay, rng)?;
        let draw_seconds = td.elapsed().as_secs_f64();
        // The actor's, the critic's and the discriminator's losses and gradients are independent
        // of each other: they run side by side on the pool, so one part's serial stretches (small
        // heads, pointwise losses) leave the other core to the others' products. Each part's
        // arithmetic is unchanged, so the results do not depend on the thread count.
        let joined = std::time::Instant::now();
        let ((actor, ta), ((critic, tc), (disc, tdisc))) = rayon::join(
            || timed(|| self.actor_grads(cfg, b, idx, &next_idx, &u)),
            || {
                rayon::join(
                    || {
                        timed(|| {
                            let mut stats = UpdateStats::default();
                            self.critic_grads(cfg, b, idx, &next_idx, &u, &mut stats).map(|g| (g, stats))
                        })
                    },
                    || timed(|| self.shared_disc_grads(disc_windows)),
                )
            },
        );
        let joined = joined.elapsed().as_secs_f64();
        let (mut g_actor, mut g_std, mut stats) = actor?;
        let (mut g_critic, critic_stats) = critic?;
        let (g_disc, disc_stats) = disc?;
        stats.value = critic_stats.value;
        stats.l2c2_value = critic_stats.l2c2_value;
        let disc_ran = disc_stats.is_some();
        stats.disc = disc_stats.unwrap_or_default();
        // The parts overlapped: the discriminator is charged its share of the joined wall time
        // in proportion to its own run time.
        stats.disc_seconds = draw_seconds + joined * tdisc / (ta + tc + tdisc).max(1e-12);
        if cfg.ppo.schedule == LrSchedule::Adaptive && stats.kl.is_finite() {
            let target = cfg.ppo.desired_kl as f64;
            if stats.kl > 2.0 * target {
                self.lr = (self.lr / 1.5).max(cfg.ppo.lr_min);
            } else if stats.kl > 0.0 && stats.kl < 0.5 * target {
                self.lr = (self.lr * 1.5).min(cfg.ppo.lr_max);
            }
        }
        let losses_finite = [
            stats.surrogate,
            stats.value,
            stats.l2c2_policy,
            stats.l2c2_value,
            stats.disc.loss,
            stats.disc.penalty,
        ]
        .iter()
        .all(|v| v.is_finite());
        let norm = clip_grad_norm(&mut [&mut g_actor, &mut g_std, &mut g_critic], cfg.ppo.max_grad_norm);
        stats.grad_norm = norm as f64;
        if !losses_finite || !norm.is_finite() || g_disc.iter().any(|g| !g.is_finite()) {
            stats.skipped_steps = 1;
            tracing::warn!(kl = stats.kl, norm, "non-finite loss or gradient: minibatch step skipped");
            return Ok(stats);
        }
        let lr = self.lr;
        self.opt.actor.step(self.ac.actor.params_mut(), &g_actor, lr);
        self.opt.std.step(&mut self.ac.std, &g_std, lr);
        self.opt.critic.step(self.ac.critic.params_mut(), &g_critic, lr);
        if let (true, Some(disc)) = (disc_ran, &mut self.disc) {
            disc.apply_step(&mut self.opt.disc_trunk, &mut self.opt.disc_head, &g_disc, lr);
        }
        Ok(stats)
    }

    /// The actor's part of a minibatch step: KL to the rollout's policy, the clipped surrogate
    /// with the entropy bonus, the reference-action term, L2C2; returns the actor's and the
    /// standard deviations' gradients and the statistics it fills.
    fn actor_grads(
        &self,
        cfg: &LearnConfig,
        b: &RolloutBatch,
        idx: &[usize],
        next_idx: &[usize],
        u: &[f32],
    ) -> Result<(Vec<f32>, Vec<f32>, UpdateStats), LearnError> {
        let (ppo, l2c2) = (&cfg.ppo, &cfg.l2c2);
        let n = idx.len();
        let na = self.ac.std.len();
        let cache = self.ac.actor.forward(b.actor_obs.gather_rows(idx))?;
        let std = self.ac.effective_std();
        let mean = &cache.output().data;
        let old_means = b.means.gather_rows(idx);
        let kl = (0..n)
            .map(|i| gaussian_kl(old_means.row(i), &b.std, &mean[i * na..(i + 1) * na], &std))
            .sum::<f64>()
            / n as f64;
        let actions = b.actions.gather_rows(idx);
        let old_lp: Vec<f32> = idx.iter().map(|&i| b.log_probs[i]).collect();
        let adv: Vec<f32> = idx.iter().map(|&i| b.advantages[i]).collect();
        let pl = policy_loss(&PolicyLossInput {
            mean,
            std: &std,
            actions: &actions.data,
            old_log_prob: &old_lp,
            advantages: &adv,
            clip: ppo.clip as f64,
            entropy_coef: ppo.entropy_coef as f64,
        });
        let mut g_actor = vec![0.0f32; self.ac.actor.num_params()];
        let mut g_std = pl.d_std;
        for (g, s) in g_std.iter_mut().zip(&self.ac.std) {
            if *s < MIN_STD {
                *g = 0.0; // the floor max(s, MIN_STD) passes no gradient
            }
        }
        let mut d_mean = Matrix { rows: n, cols: na, data: pl.d_mean };
        let mut stats = UpdateStats {
            surrogate: pl.surrogate,
            entropy: pl.entropy,
            kl,
            reference_action_mse: f64::NAN,
            ..Default::default()
        };
        if let Some(labels) = &b.reference {
            let present: Vec<bool> = idx.iter().map(|&i| labels.present[i]).collect();
            let labelled = present.iter().filter(|p| **p).count();
            if labelled > 0 {
                let target = labels.actions.gather_rows(idx);
                let coef = b.reference_weight as f64;
                let (loss, g) = reference_action_loss(mean, &target.data, &present, na, coef);
                d_mean.data.iter_mut().zip(&g).for_each(|(d, g)| *d += g);
                stats.reference_action_mse = loss / coef * n as f64 / labelled as f64;
            }
        }
        if l2c2.enabled {
            let mixed = mix(&b.actor_obs, idx, next_idx, u);
            let cm = self.ac.actor.forward(mixed)?;
            let (l, ga, gb) = smoothness_loss(mean, &cm.output().data, l2c2.policy_coef as f64);
            stats.l2c2_policy = l;
            d_mean.data.iter_mut().zip(&ga).for_each(|(d, g)| *d += g);
            self.ac.actor.backward(&cm, &Matrix { rows: n, cols: na, data: gb }, &mut g_actor, false)?;
        }
        self.ac.actor.backward(&cache, &d_mean, &mut g_actor, false)?;
        Ok((g_actor, g_std, stats))
    }

    /// With `amp.optimizer = "shared"`: the policy windows of this minibatch (from the replay
    /// buffer when on, else the minibatch's valid windows) and as many reference windows.
    fn shared_disc_windows<'s>(
        &self,
        cfg: &LearnConfig,
        b: &RolloutBatch,
        idx: &[usize],
        expert: &mut Option<&mut (dyn ExpertSource + 's)>,
        replay: Option<&ReplayBuffer>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Option<(Matrix, Matrix)>, LearnError> {
        let (true, Some(_), Some(amp), Some(source)) =
            (cfg.amp.optimizer == DiscOptimizer::Shared, &self.disc, &b.amp, expert.as_deref_mut())
        else {
            return Ok(None);
        };
        let policy = match replay {
            Some(r) if r.len > 0 => Some(r.sample(idx.len(), rng)),
            _ => {
                let valid: Vec<usize> = idx.iter().copied().filter(|&i| b.amp_valid[i]).collect();
                (!valid.is_empty()).then(|| amp.gather_rows(&valid))
            }
        };
        policy.map(|policy| Ok((expert_windows(source, policy.rows, amp.cols, rng)?, policy))).transpose()
    }

    /// The discriminator's loss and gradient on `(reference, policy)` windows; an empty gradient
    /// of the right size and no statistics without them.
    fn shared_disc_grads(
        &self,
        windows: Option<(Matrix, Matrix)>,
    ) -> Result<(Vec<f32>, Option<DiscStats>), LearnError> {
        let mut g = vec![0.0f32; self.disc.as_ref().map_or(0, |d| d.net.num_params())];
        let stats = match (&self.disc, windows) {
            (Some(disc), Some((reference, policy))) => Some(disc.loss_and_grad(reference, policy, &mut g)?),
            _ => None,
        };
        Ok((g, stats))
    }

    /// `amp.optimizer = "own"`: `amp.updates_per_iteration` discriminator steps of
    /// `amp.batch_size` policy windows (from the replay buffer when on, else the rollout's valid
    /// windows) against as many reference windows, at `amp.learning_rate`. Returns the mean
    /// statistics and the steps skipped for non-finite values.
    fn own_discriminator_updates<'s>(
        &mut self,
        cfg: &LearnConfig,
        b: &RolloutBatch,
        expert: &mut Option<&mut (dyn ExpertSource + 's)>,
        replay: Option<&ReplayBuffer>,
        rng: &mut ChaCha8Rng,
    ) -> Result<(DiscStats, u64), LearnError> {
        let (Some(amp), Some(source)) = (&b.amp, expert.as_deref_mut()) else {
            return Ok((DiscStats::default(), 0));
        };
        let valid: Vec<usize> = (0..b.len()).filter(|&i| b.amp_valid[i]).collect();
        let (mut sum, mut done, mut skipped) = (DiscStats::default(), 0u64, 0u64);
        for _ in 0..cfg.amp.updates_per_iteration {
            let n = cfg.amp.batch_size;
            let policy = match replay {
                Some(r) if r.len > 0 => r.sample(n, rng),
                _ if valid.is_empty() => break,
                _ => amp.gather_rows(
                    &(0..n).map(|_| valid[rng.random_range(0..valid.len())]).collect::<Vec<_>>(),
                ),
            };
            let reference = expert_windows(source, n, amp.cols, rng)?;
            let Some(disc) = &mut self.disc else { break };
            let o = &mut self.opt;
            match disc.train_step(
                &mut o.disc_trunk,
                &mut o.disc_head,
                reference,
                policy,
                cfg.amp.learning_rate,
            )? {
                Some(st) => {
                    sum.add(&st);
                    done += 1;
                }
                None => skipped += 1,
            }
        }
        Ok((sum.scaled(1.0 / done.max(1) as f64), skipped))
    }
}

/// `n` reference windows of width `cols` from `source`.
pub(crate) fn expert_windows(
    source: &mut dyn ExpertSource,
    n: usize,
    cols: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Matrix, LearnError> {
    let reference = source.sample(n, rng).map_err(|e| LearnError::Env(format!("expert source: {e}")))?;
    reference.expect_cols(cols, "expert windows from ExpertSource::sample")?;
    Ok(reference)
}
impl Learner {
    /// Value loss (+ L2C2 value term) gradients of the critic.
    fn critic_grads(
        &self,
        cfg: &LearnConfig,
        b: &RolloutBatch,
        idx: &[usize],
        next_idx: &[usize],
        u: &[f32],
        stats: &mut UpdateStats,
    ) -> Result<Vec<f32>, LearnError> {
        let critic: &Mlp = &self.ac.critic;
        let heads = critic.spec().output;
        let n = idx.len();
        let cache = critic.forward(b.critic_obs.gather_rows(idx))?;
        let values = &cache.output().data;
        let old = b.values.gather_rows(idx);
        let ret = b.returns.gather_rows(idx);
        let (vl, gv) = value_loss(
            values,
            &old.data,
            &ret.data,
            cfg.ppo.value_clip.map(f64::from),
            cfg.ppo.value_coef as f64,
        );
        stats.value = vl;
        let mut g = vec![0.0f32; critic.num_params()];
        let mut dv = Matrix { rows: n, cols: heads, data: gv };
        if cfg.l2c2.enabled {
            let cm = critic.forward(mix(&b.critic_obs, idx, next_idx, u))?;
            let (l, ga, gb) = smoothness_loss(values, &cm.output().data, cfg.l2c2.value_coef as f64);
            stats.l2c2_value = l;
            dv.data.iter_mut().zip(&ga).for_each(|(d, g)| *d += g);
            critic.backward(&cm, &Matrix { rows: n, cols: heads, data: gb }, &mut g, false)?;
        }
        critic.backward(&cache, &dv, &mut g, false)?;
        Ok(g)
    }
}

/// Runs `f` and returns its result with its wall time (s).
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = std::time::Instant::now();
    let out = f();
    (out, t.elapsed().as_secs_f64())
}

/// `o + u·(o_next − o)` row by row (L2C2's mixed observation; `u` already masked by not-done).
fn mix(obs: &Matrix, idx: &[usize], next_idx: &[usize], u: &[f32]) -> Matrix {
    let mut out = Matrix::zeros(idx.len(), obs.cols);
    for (k, (&i, &j)) in idx.iter().zip(next_idx).enumerate() {
        let (a, b) = (obs.row(i), obs.row(j));
        for ((o, x), y) in out.row_mut(k).iter_mut().zip(a).zip(b) {
            *o = x + u[k] * (y - x);
        }
    }
    out
}
