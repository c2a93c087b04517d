//! The off-policy training loop over a [`VecEnv`]: act with per-env exploration noise, store
//! every transition, and interleave critic, actor and discriminator steps with the env steps.
//!
//! An iteration is `steps_per_env` vector steps (for logging and checkpoints, as PPO's
//! rollout). Rewards are composed when a batch is drawn: the env channel from the stored
//! unweighted terms with the run's [`RewardComposer`], the style channel from the stored
//! discriminator windows under the *current* discriminator, combined with the same
//! coefficients as PPO (`learn.reward`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::config::LearnConfig;
use crate::discriminator::Discriminator;
use crate::env::{EnvSpec, ExpertSource, Observations, VecEnv};
use crate::error::LearnError;
use crate::inference::squash_to_action;
use crate::linalg::Matrix;
use crate::logger::IterationLog;
use crate::normalizer::Normalizer;
use crate::ppo::expert_windows;
use crate::reward::RewardComposer;
use crate::runner::{EpisodeStats, Iterate, PhaseTimer, check_step, train_loop};

use super::learner::{Batch, OffPolicyLearner};
use super::replay::{RowLayout, StepRecord, Transitions};

/// Run state besides the networks.
#[derive(Clone, Debug, PartialEq)]
pub struct OffPolicyState {
    /// Iterations completed.
    pub iteration: usize,
    /// Env steps taken (summed over envs).
    pub env_steps: u64,
    /// The learner's random stream (exploration, batches, smoothing noise, discriminator).
    pub rng: ChaCha8Rng,
    /// Raw observations the next step acts on.
    pub obs: Observations,
    /// Actor observation normalizer.
    pub actor_norm: Option<Normalizer>,
    /// Critic observation normalizer.
    pub critic_norm: Option<Normalizer>,
    /// Per-env exploration σ (squashed units).
    pub explore_std: Vec<f32>,
    /// Fractional critic steps owed (`updates_per_step` accumulates here).
    pub update_credit: f32,
    /// Fractional discriminator steps owed.
    pub disc_credit: f32,
    /// Return so far of each env's running episode.
    pub episode_return: Vec<f32>,
    /// Length so far of each env's running episode.
    pub episode_length: Vec<u64>,
}

/// Trains a squashed deterministic policy with twin critics from replayed transitions.
pub struct OffPolicyRunner<E: VecEnv> {
    /// Configuration in effect.
    pub cfg: LearnConfig,
    spec: EnvSpec,
    env: E,
    expert: Option<Box<dyn ExpertSource>>,
    /// Networks and optimizers.
    pub learner: OffPolicyLearner,
    /// Run state.
    pub state: OffPolicyState,
    /// Replay buffer.
    pub buffer: Transitions,
    composer: RewardComposer,
    low: Vec<f32>,
    high: Vec<f32>,
    out_dir: Option<PathBuf>,
}

/// Accumulated learner statistics of one iteration.
#[derive(Default)]
struct LearnStats {
    critic_loss: f64,
    q_mean: f64,
    critic_steps: u64,
    actor_loss: f64,
    actor_steps: u64,
    disc: crate::discriminator::DiscStats,
    disc_steps: u64,
    skipped: u64,
}

/// The action range `(low, high)` per dimension: the env's declared bounds (else [−1, 1]),
/// clipped to ±`limit` when `limit > 0`.
pub fn action_range(spec: &EnvSpec, limit: f32) -> (Vec<f32>, Vec<f32>) {
    let (lo, hi): (Vec<f32>, Vec<f32>) = match &spec.action_bounds {
        Some(b) if b.len() == spec.action_dim => {
            (b.iter().map(|r| r[0]).collect(), b.iter().map(|r| r[1]).collect())
        }
        _ => (vec![-1.0; spec.action_dim], vec![1.0; spec.action_dim]),
    };
    if limit > 0.0 {
        (lo.iter().map(|v| v.max(-limit)).collect(), hi.iter().map(|v| v.min(limit)).collect())
    } else {
        (lo, hi)
    }
}

impl<E: VecEnv> OffPolicyRunner<E> {
    /// A fresh run: networks from `cfg.seed`, envs reset with the same seed. `out_dir` receives
    /// `train.csv`, `train.jsonl` and checkpoints; `expert` is required when the env declares
    /// an AMP observation.
    pub fn new(
        cfg: LearnConfig,
        mut env: E,
        expert: Option<Box<dyn ExpertSource>>,
        out_dir: Option<PathBuf>,
    ) -> Result<Self, LearnError> {
        cfg.validate()?;
        let spec = env.spec();
        RewardComposer::new(&cfg.reward, &spec)?;
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let disc = match (&spec.amp_obs, &expert) {
            (Some(amp), Some(_)) => Some(Discriminator::new(&cfg.amp, amp.dim(), &mut rng)),
            (Some(_), None) => {
                return Err(LearnError::Env(
                    "the env declares an AMP observation but no ExpertSource was given".into(),
                ));
            }
            (None, _) => None,
        };
        let op = &cfg.off_policy;
        let learner = OffPolicyLearner::new(
            op,
            spec.actor_obs.dim(),
            spec.critic_obs.dim(),
            spec.action_dim,
            disc,
            (cfg.amp.weight_decay_trunk, cfg.amp.weight_decay_head),
            &mut rng,
        );
        let obs = env.reset(cfg.seed).map_err(|e| LearnError::Env(format!("VecEnv::reset: {e}")))?;
        let n = env.num_envs();
        let layout = RowLayout {
            actor: spec.actor_obs.dim(),
            critic: spec.critic_obs.dim(),
            action: spec.action_dim,
            terms: spec.reward_terms.len(),
            amp: if learner.disc.is_some() { spec.amp_obs.as_ref().map_or(0, |s| s.dim()) } else { 0 },
        };
        let buffer = Transitions::with_memory(layout, n, op.buffer_mib, op.n_step + 2);
        let norm = |d: usize| op.normalize_obs.then(|| Normalizer::new(d, 5.0));
        let explore_std = (0..n).map(|_| draw_std(op.exploration_std, &mut rng)).collect();
        let state = OffPolicyState {
            iteration: 0,
            env_steps: 0,
            rng,
            obs,
            actor_norm: norm(spec.actor_obs.dim()),
            critic_norm: norm(spec.critic_obs.dim()),
            explore_std,
            update_credit: 0.0,
            disc_credit: 0.0,
            episode_return: vec![0.0; n],
            episode_length: vec![0; n],
        };
        tracing::info!(
            capacity_transitions = buffer.capacity_steps * n,
            mib = op.buffer_mib,
            "off-policy replay buffer"
        );
        Self::from_parts(cfg, env, expert, learner, state, buffer, out_dir)
    }

    /// Assembles a runner from restored parts.
    pub(crate) fn from_parts(
        cfg: LearnConfig,
        env: E,
        expert: Option<Box<dyn ExpertSource>>,
        learner: OffPolicyLearner,
        state: OffPolicyState,
        buffer: Transitions,
        out_dir: Option<PathBuf>,
    ) -> Result<Self, LearnError> {
        let spec = env.spec();
        let composer = RewardComposer::new(&cfg.reward, &spec)?;
        let (low, high) = action_range(&spec, cfg.off_policy.action_limit);
        Ok(Self { cfg, spec, env, expert, learner, state, buffer, composer, low, high, out_dir })
    }

    /// The env's declaration.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The environment.
    pub fn env(&self) -> &E {
        &self.env
    }

    /// The environment, mutably.
    pub fn env_mut(&mut self) -> &mut E {
        &mut self.env
    }

    /// The action range `(low, high)` the squashed actor maps onto.
    pub fn action_range(&self) -> (&[f32], &[f32]) {
        (&self.low, &self.high)
    }

    /// Output directory, if any.
    pub fn out_dir(&self) -> Option<&Path> {
        self.out_dir.as_deref()
    }

    /// Trains `iterations` more iterations (see [`crate::Runner::train`]).
    pub fn train(&mut self, iterations: usize) -> Result<Vec<IterationLog>, LearnError> {
        self.train_until(iterations, None)
    }

    /// As [`OffPolicyRunner::train`], stopping after the first iteration that ends past
    /// `deadline`, with a checkpoint (and the replay buffer, when `save_buffer`).
    pub fn train_until(
        &mut self,
        iterations: usize,
        deadline: Option<Instant>,
    ) -> Result<Vec<IterationLog>, LearnError> {
        train_loop(self, iterations, deadline)
    }

    fn normalize(&mut self, actor: &mut Matrix, critic: &mut Matrix, update: bool) {
        if let Some(nrm) = &mut self.state.actor_norm {
            if update {
                nrm.update(actor);
            }
            nrm.apply(actor);
        }
        if let Some(nrm) = &mut self.state.critic_norm {
            if update {
                nrm.update(critic);
            }
            nrm.apply(critic);
        }
    }

    /// One iteration: `steps_per_env` env steps, each followed by its share of updates.
    fn iterate(&mut self) -> Result<IterationLog, LearnError> {
        let t0 = Instant::now();
        self.env.set_training_progress(self.state.env_steps);
        let n = self.env.num_envs();
        let w_style = self.cfg.reward.style.weight(self.state.iteration);
        let (a_env, a_style) = self.composer.channel_coefs(w_style);
        let mut timer = PhaseTimer::default();
        let mut episodes = EpisodeStats::default();
        let mut ls = LearnStats::default();
        let mut terms_sum = vec![0.0f64; self.spec.reward_terms.len()];
        let mut info_sum = vec![0.0f64; self.spec.info_names.len()];
        let (mut r_total, mut r_env_sum, mut r_style_sum, mut logit_sum, mut nonfinite) =
            (0.0, 0.0, 0.0, 0.0, 0u64);
        let na = self.spec.action_dim;
        for _ in 0..self.cfg.steps_per_env {
            let tl = Instant::now();
            let raw = self.state.obs.clone();
            let (mut ao, mut co) = (raw.actor.clone(), raw.critic.clone());
            self.normalize(&mut ao, &mut co, true);
            let mut y = self.learner.act(&ao)?;
            for e in 0..n {
                let sd = self.state.explore_std[e];
                for v in y.row_mut(e) {
                    let eps: f32 = self.state.rng.sample(StandardNormal);
                    *v = (*v + sd * eps).clamp(-1.0, 1.0);
                }
            }
            let mut actions = y.clone();
            for row in actions.data.chunks_exact_mut(na) {
                for ((v, lo), hi) in row.iter_mut().zip(&self.low).zip(&self.high) {
                    *v = squash_to_action(*v, *lo, *hi);
                }
            }
            timer.learner += tl.elapsed().as_secs_f64();
            let ts = Instant::now();
            let mut out =
                self.env.step(&actions).map_err(|e| LearnError::Env(format!("VecEnv::step: {e}")))?;
            timer.env_step += ts.elapsed().as_secs_f64();
            nonfinite += check_step(&self.spec, &mut out, n)?;
            let td = Instant::now();
            let (style, logits) = match (&self.learner.disc, &out.amp) {
                (Some(d), Some(w)) => d.style_rewards_masked(w, &out.amp_valid)?,
                _ => (vec![0.0; n], vec![0.0; n]),
            };
            timer.discriminator += td.elapsed().as_secs_f64();
            self.buffer.push(&StepRecord {
                actor: &raw.actor,
                critic: &raw.critic,
                actions: &y,
                terms: &out.rewards,
                dones: &out.dones,
                timeouts: &out.timeouts,
                amp: if self.learner.disc.is_some() { out.amp.as_ref() } else { None },
                amp_valid: &out.amp_valid,
                terminal: &out.terminal_obs,
            })?;
            for e in 0..n {
                let terms = out.rewards.row(e);
                let r_env = self.composer.env_reward(terms, out.dones[e] && !out.timeouts[e]);
                let total = a_env * r_env + a_style * style[e];
                terms.iter().zip(&mut terms_sum).for_each(|(r, s)| *s += *r as f64);
                out.info.row(e).iter().zip(&mut info_sum).for_each(|(r, s)| *s += *r as f64);
                r_total += total as f64;
                r_env_sum += r_env as f64;
                r_style_sum += style[e] as f64;
                logit_sum += logits[e] as f64;
                self.state.episode_return[e] += total;
                self.state.episode_length[e] += 1;
                if out.dones[e] {
                    episodes.finish(self.state.episode_return[e], self.state.episode_length[e]);
                    self.state.episode_return[e] = 0.0;
                    self.state.episode_length[e] = 0;
                    self.state.explore_std[e] =
                        draw_std(self.cfg.off_policy.exploration_std, &mut self.state.rng);
                }
            }
            out.episodes.iter().for_each(|ep| episodes.grade(ep));
            self.state.obs = out.obs;
            self.state.env_steps += n as u64;
            self.updates(&mut ls, &mut timer, (a_env, a_style))?;
        }
        let wall = t0.elapsed().as_secs_f64().max(1e-9);
        let steps = (self.cfg.steps_per_env * n) as f64;
        let iteration = self.state.iteration;
        self.state.iteration += 1;
        let names = |v: &[f64], keys: Vec<&String>| {
            keys.into_iter().cloned().zip(v.iter().map(|x| x / steps)).collect::<BTreeMap<_, _>>()
        };
        let per = |x: f64, k: u64| if k > 0 { x / k as f64 } else { f64::NAN };
        let physics = self.env.take_physics_share().unwrap_or(1.0);
        let mean_std = self.state.explore_std.iter().map(|s| *s as f64).sum::<f64>() / n.max(1) as f64;
        Ok(IterationLog {
            iteration,
            env_steps: self.state.env_steps,
            env_steps_per_s: steps / wall,
            time_split: timer.split(wall, physics),
            style_weight: w_style as f64,
            reward_total: r_total / steps,
            reward_env: r_env_sum / steps,
            reward_style: r_style_sum / steps,
            episode_return: episodes.return_sum / episodes.count as f64,
            episode_length: episodes.length_sum / episodes.count as f64,
            episodes: episodes.count,
            success_rate: episodes.success_rate(),
            success_episodes: episodes.graded,
            blowups: episodes.blowups,
            reward_terms: names(&terms_sum, self.spec.reward_terms.iter().map(|t| &t.name).collect()),
            info: names(&info_sum, self.spec.info_names.iter().collect()),
            disc_logit_policy: logit_sum / steps,
            disc_logit_expert: per(ls.disc.logit_expert, ls.disc_steps),
            disc_accuracy: per(ls.disc.accuracy, ls.disc_steps),
            disc_loss: per(ls.disc.loss, ls.disc_steps),
            grad_penalty: per(ls.disc.penalty, ls.disc_steps),
            policy_loss: per(ls.actor_loss, ls.actor_steps),
            value_loss: per(ls.critic_loss, ls.critic_steps),
            entropy: f64::NAN,
            l2c2_policy: f64::NAN,
            l2c2_value: f64::NAN,
            kl: f64::NAN,
            learning_rate: self.cfg.off_policy.actor_lr as f64,
            action_std: mean_std,
            grad_norm: f64::NAN,
            q_mean: per(ls.q_mean, ls.critic_steps),
            nonfinite_env_values: nonfinite,
            skipped_steps: ls.skipped,
            reference_action_weight: 0.0,
            reference_action_share: 0.0,
            reference_action_mse: f64::NAN,
        })
    }

    /// The updates owed after one env step: critic steps (with delayed actor steps) and
    /// discriminator steps, by their per-step rates.
    fn updates(
        &mut self,
        ls: &mut LearnStats,
        timer: &mut PhaseTimer,
        coefs: (f32, f32),
    ) -> Result<(), LearnError> {
        let op = self.cfg.off_policy.clone();
        let started = self.buffer.steps_pushed >= op.learning_starts as u64 && self.buffer.ready(op.n_step);
        if !started {
            return Ok(());
        }
        self.state.update_credit += op.updates_per_step;
        while self.state.update_credit >= 1.0 {
            self.state.update_credit -= 1.0;
            let td = Instant::now();
            let batch = self.batch(coefs)?;
            timer.discriminator += td.elapsed().as_secs_f64();
            let tl = Instant::now();
            match self.learner.critic_step(&op, &batch, &mut self.state.rng)? {
                Some(c) => {
                    ls.critic_loss += c.loss;
                    ls.q_mean += c.q_mean;
                    ls.critic_steps += 1;
                }
                None => ls.skipped += 1,
            }
            if self.learner.critic_steps.is_multiple_of(op.policy_delay as u64) {
                match self.learner.actor_step(&op, &batch)? {
                    Some(l) => {
                        ls.actor_loss += l;
                        ls.actor_steps += 1;
                    }
                    None => ls.skipped += 1,
                }
            }
            timer.learner += tl.elapsed().as_secs_f64();
        }
        if self.learner.disc.is_none() {
            return Ok(());
        }
        self.state.disc_credit += op.disc_updates_per_step;
        let td = Instant::now();
        while self.state.disc_credit >= 1.0 {
            self.state.disc_credit -= 1.0;
            let nb = self.cfg.amp.batch_size;
            let policy = self.buffer.sample_windows(nb, &mut self.state.rng);
            let (Some(source), Some(disc)) = (self.expert.as_deref_mut(), self.learner.disc.as_mut()) else {
                break;
            };
            if policy.rows == 0 {
                break;
            }
            let reference = expert_windows(source, policy.rows, policy.cols, &mut self.state.rng)?;
            let o = &mut self.learner.opt;
            match disc.train_step(
                &mut o.disc_trunk,
                &mut o.disc_head,
                reference,
                policy,
                self.cfg.amp.learning_rate,
            )? {
                Some(st) => {
                    ls.disc.add(&st);
                    ls.disc_steps += 1;
                }
                None => ls.skipped += 1,
            }
        }
        timer.discriminator += td.elapsed().as_secs_f64();
        Ok(())
    }

    /// Draws a batch and composes its n-step returns with the current discriminator.
    fn batch(&mut self, (a_env, a_style): (f32, f32)) -> Result<Batch, LearnError> {
        let op = &self.cfg.off_policy;
        let b = op.batch_size;
        let samples = self.buffer.sample(b, op.n_step, &mut self.state.rng);
        let l = self.buffer.layout;
        // Style rewards of every row of every chain, in one discriminator pass.
        let chain_rows: Vec<usize> = samples.iter().flat_map(|s| s.rows.iter().copied()).collect();
        let style: Vec<f32> = match &self.learner.disc {
            Some(d) if l.amp > 0 => {
                let mut w = Matrix::zeros(chain_rows.len(), l.amp);
                let mut valid = Vec::with_capacity(chain_rows.len());
                for (k, r) in chain_rows.iter().enumerate() {
                    w.row_mut(k).copy_from_slice(self.buffer.amp_window(*r));
                    valid.push(self.buffer.amp_valid(*r));
                }
                d.style_rewards_masked(&w, &valid)?.0
            }
            _ => vec![0.0; chain_rows.len()],
        };
        let mut batch = Batch {
            actor_obs: Matrix::zeros(b, l.actor),
            critic_obs: Matrix::zeros(b, l.critic),
            actions: Matrix::zeros(b, l.action),
            returns: Vec::with_capacity(b),
            discounts: Vec::with_capacity(b),
            next_actor_obs: Matrix::zeros(b, l.actor),
            next_critic_obs: Matrix::zeros(b, l.critic),
        };
        let mut k = 0;
        for (i, s) in samples.iter().enumerate() {
            let first = s.rows[0];
            batch.actor_obs.row_mut(i).copy_from_slice(self.buffer.actor_obs(first));
            batch.critic_obs.row_mut(i).copy_from_slice(self.buffer.critic_obs(first));
            batch.actions.row_mut(i).copy_from_slice(self.buffer.action(first));
            let mut g = 0.0f32;
            let mut disc = 1.0f32;
            for r in &s.rows {
                let r_env = self.composer.env_reward(self.buffer.terms(*r), self.buffer.terminated(*r));
                g += disc * (a_env * r_env + a_style * style[k]);
                disc *= op.gamma;
                k += 1;
            }
            match self.buffer.bootstrap_obs(s.bootstrap) {
                Some((a, c)) => {
                    batch.next_actor_obs.row_mut(i).copy_from_slice(a);
                    batch.next_critic_obs.row_mut(i).copy_from_slice(c);
                    batch.discounts.push(disc);
                }
                None => batch.discounts.push(0.0),
            }
            batch.returns.push(g);
        }
        let (mut ao, mut co) = (std::mem::take(&mut batch.actor_obs), std::mem::take(&mut batch.critic_obs));
        self.normalize(&mut ao, &mut co, false);
        let (mut nao, mut nco) =
            (std::mem::take(&mut batch.next_actor_obs), std::mem::take(&mut batch.next_critic_obs));
        self.normalize(&mut nao, &mut nco, false);
        batch.actor_obs = ao;
        batch.critic_obs = co;
        batch.next_actor_obs = nao;
        batch.next_critic_obs = nco;
        Ok(batch)
    }
}

impl<E: VecEnv> Iterate for OffPolicyRunner<E> {
    fn iterate(&mut self) -> Result<IterationLog, LearnError> {
        OffPolicyRunner::iterate(self)
    }
    fn iteration(&self) -> usize {
        self.state.iteration
    }
    fn out_dir(&self) -> Option<&Path> {
        self.out_dir.as_deref()
    }
    fn save_every(&self) -> usize {
        self.cfg.save_every
    }
    fn save(&self, dir: &Path, last: bool) -> Result<(), LearnError> {
        self.save_checkpoint(&dir.join(format!("model_{}.ckpt", self.state.iteration)))?;
        if last && self.cfg.off_policy.save_buffer {
            self.save_buffer(&dir.join(super::REPLAY_FILE))?;
        }
        Ok(())
    }
}

/// A per-env exploration σ, uniform in `[lo, hi]`.
fn draw_std([lo, hi]: [f32; 2], rng: &mut ChaCha8Rng) -> f32 {
    if hi > lo { rng.random_range(lo..=hi) } else { lo }
}
