//! The training loop over a [`VecEnv`]: rollouts, reward composition, GAE per critic head,
//! PPO + AMP updates, per-iteration logs and bit-exact checkpoints.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::config::{Bootstrap, LearnConfig};
use crate::discriminator::{Discriminator, ReplayBuffer};
use crate::env::{EnvSpec, EpisodeSummary, ExpertSource, Observations, ReferenceActions, StepOut, VecEnv};
use crate::error::LearnError;
use crate::gae::{gae, normalize};
use crate::linalg::Matrix;
use crate::logger::{IterationLog, IterationLogger, TimeSplit};
use crate::normalizer::Normalizer;
use crate::policy::ActorCritic;
use crate::ppo::{Learner, RolloutBatch};
use crate::reward::RewardComposer;

/// Run state besides the networks: what a bit-exact resume needs.
#[derive(Clone, Debug, PartialEq)]
pub struct RunState {
    /// Iterations completed.
    pub iteration: usize,
    /// Env steps taken (summed over envs).
    pub env_steps: u64,
    /// The learner's random stream (actions, minibatches, L2C2, expert sampling).
    pub rng: ChaCha8Rng,
    /// Raw (unnormalised) observations the next step acts on.
    pub obs: Observations,
    /// Actor observation normalizer, if enabled.
    pub actor_norm: Option<Normalizer>,
    /// Critic observation normalizer, if enabled.
    pub critic_norm: Option<Normalizer>,
    /// Policy-window replay buffer, if enabled.
    pub replay: Option<ReplayBuffer>,
    /// Return so far of each env's running episode.
    pub episode_return: Vec<f32>,
    /// Length so far of each env's running episode.
    pub episode_length: Vec<u64>,
}

/// Trains a policy on an environment.
pub struct Runner<E: VecEnv> {
    /// Configuration in effect.
    pub cfg: LearnConfig,
    spec: EnvSpec,
    env: E,
    expert: Option<Box<dyn ExpertSource>>,
    /// Networks and optimizers.
    pub learner: Learner,
    /// Run state.
    pub state: RunState,
    composer: RewardComposer,
    out_dir: Option<PathBuf>,
}

/// What the shared training loop ([`train_loop`]) needs from a learner's runner.
pub(crate) trait Iterate {
    /// Runs one iteration and returns its log.
    fn iterate(&mut self) -> Result<IterationLog, LearnError>;
    /// Iterations completed.
    fn iteration(&self) -> usize;
    /// Where logs and checkpoints go, if anywhere.
    fn out_dir(&self) -> Option<&Path>;
    /// Checkpoint period in iterations (0: only the last).
    fn save_every(&self) -> usize;
    /// Writes the checkpoint of the current iteration into `dir`; `last` for the run's final one.
    fn save(&self, dir: &Path, last: bool) -> Result<(), LearnError>;
}

/// Runs up to `iterations` iterations: each logged (console, `train.csv`, `train.jsonl`),
/// a checkpoint every `save_every` and at the end, stopping after the first iteration that
/// ends past `deadline`.
pub(crate) fn train_loop<T: Iterate>(
    t: &mut T,
    iterations: usize,
    deadline: Option<Instant>,
) -> Result<Vec<IterationLog>, LearnError> {
    let first = t.iteration();
    let mut logger = match t.out_dir() {
        Some(d) => Some(IterationLogger::open(d, first, first + iterations)?),
        None => None,
    };
    let mut logs = Vec::with_capacity(iterations);
    for _ in 0..iterations {
        let log = t.iterate()?;
        tracing::info!("{}", log.summary());
        if let Some(l) = &mut logger {
            l.write(&log)?;
        }
        logs.push(log);
        let it = t.iteration();
        let out_of_time = deadline.is_some_and(|d| Instant::now() >= d);
        let last = it == first + iterations || out_of_time;
        if let Some(dir) = t.out_dir().map(Path::to_path_buf) {
            let every = t.save_every();
            if (every > 0 && it.is_multiple_of(every)) || last {
                t.save(&dir, last)?;
            }
        }
        if out_of_time {
            tracing::info!(iteration = it, "time limit reached; stopping");
            break;
        }
    }
    if let Some(l) = &logger {
        l.finish();
    }
    Ok(logs)
}

impl<E: VecEnv> Iterate for Runner<E> {
    fn iterate(&mut self) -> Result<IterationLog, LearnError> {
        Runner::iterate(self)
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
    fn save(&self, dir: &Path, _last: bool) -> Result<(), LearnError> {
        self.save_checkpoint(&dir.join(format!("model_{}.ckpt", self.state.iteration)))
    }
}

/// Statistics of one rollout, for the log.
#[derive(Default)]
struct RolloutStats {
    terms: Vec<f64>,
    info: Vec<f64>,
    reward_total: f64,
    reward_env: f64,
    reward_style: f64,
    logit_policy: f64,
    episodes: EpisodeStats,
    nonfinite: u64,
    timer: PhaseTimer,
}

/// Seconds spent in each phase of an iteration.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PhaseTimer {
    /// Inside `VecEnv::step`.
    pub env_step: f64,
    /// Policy/value inference, returns, updates.
    pub learner: f64,
    /// Style rewards and discriminator updates.
    pub discriminator: f64,
}

impl PhaseTimer {
    /// The shares of `wall`, the env step split by its `physics_share`.
    pub fn split(&self, wall: f64, physics_share: f64) -> TimeSplit {
        TimeSplit::from_seconds(wall, self.env_step, physics_share, self.learner, self.discriminator)
    }
}

/// Returns, lengths and outcomes of the episodes that ended in an iteration.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct EpisodeStats {
    /// Episodes ended.
    pub count: u64,
    /// Sum of their returns.
    pub return_sum: f64,
    /// Sum of their lengths.
    pub length_sum: f64,
    /// Ended episodes that began at the default start and have a success test.
    pub graded: u64,
    /// Of those, the successful ones.
    pub successes: u64,
    /// Episodes truncated by a blow-up.
    pub blowups: u64,
}

impl EpisodeStats {
    /// Counts an ended episode's return and length.
    pub fn finish(&mut self, ret: f32, length: u64) {
        self.count += 1;
        self.return_sum += ret as f64;
        self.length_sum += length as f64;
    }

    /// Counts an episode's outcome: graded only from default starts, as the evaluation does.
    pub fn grade(&mut self, ep: &EpisodeSummary) {
        if ep.reason == "blow_up" {
            self.blowups += 1;
        }
        if let (false, Some(ok)) = (ep.reference_start, ep.success) {
            self.graded += 1;
            self.successes += u64::from(ok);
        }
    }

    /// Success rate over the graded episodes.
    pub fn success_rate(&self) -> Option<f64> {
        (self.graded > 0).then(|| self.successes as f64 / self.graded as f64)
    }
}

fn env_err(what: &str) -> impl Fn(crate::env::EnvError) -> LearnError + '_ {
    move |e| LearnError::Env(format!("{what}: {e}"))
}

impl<E: VecEnv> Runner<E> {
    /// A fresh run: networks from `cfg.seed`, envs reset with the same seed. `out_dir` receives
    /// `train.csv`, `train.jsonl` and checkpoints; `expert` is required when the env declares an
    /// AMP observation.
    pub fn new(
        cfg: LearnConfig,
        mut env: E,
        expert: Option<Box<dyn ExpertSource>>,
        out_dir: Option<PathBuf>,
    ) -> Result<Self, LearnError> {
        cfg.validate()?;
        let spec = env.spec();
        let composer = RewardComposer::new(&cfg.reward, &spec)?;
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let ac = ActorCritic::new(
            &cfg.networks,
            spec.actor_obs.dim(),
            spec.critic_obs.dim(),
            spec.action_dim,
            &mut rng,
        );
        let disc = match (&spec.amp_obs, &expert) {
            (Some(amp), Some(_)) => Some(Discriminator::new(&cfg.amp, amp.dim(), &mut rng)),
            (Some(_), None) => {
                return Err(LearnError::Env(
                    "the env declares an AMP observation but no ExpertSource was given".into(),
                ));
            }
            (None, _) => None,
        };
        let learner = Learner::new(&cfg, ac, disc);
        let obs = env.reset(cfg.seed).map_err(env_err("VecEnv::reset"))?;
        let n = env.num_envs();
        check_obs(&obs, &spec, n, "VecEnv::reset")?;
        let bc = cfg.reference_actions.weight;
        if bc > 0.0 && obs.reference_actions.is_none() {
            return Err(LearnError::config(
                "reference_actions.weight",
                bc,
                "expected 0: the env provides no reference actions (its task follows no reference motion)",
            ));
        }
        let norm = |d: usize| cfg.networks.normalize_obs.then(|| Normalizer::new(d, 5.0));
        let replay = match (&spec.amp_obs, cfg.amp.replay_capacity) {
            (Some(amp), c) if c > 0 => Some(ReplayBuffer::new(c, amp.dim())),
            _ => None,
        };
        let state = RunState {
            iteration: 0,
            env_steps: 0,
            rng,
            obs,
            actor_norm: norm(spec.actor_obs.dim()),
            critic_norm: norm(spec.critic_obs.dim()),
            replay,
            episode_return: vec![0.0; n],
            episode_length: vec![0; n],
        };
        Ok(Self { cfg, spec, env, expert, learner, state, composer, out_dir })
    }

    /// Assembles a runner from restored parts (used by checkpoint loading).
    pub(crate) fn from_parts(
        cfg: LearnConfig,
        env: E,
        expert: Option<Box<dyn ExpertSource>>,
        learner: Learner,
        state: RunState,
        out_dir: Option<PathBuf>,
    ) -> Result<Self, LearnError> {
        let spec = env.spec();
        let composer = RewardComposer::new(&cfg.reward, &spec)?;
        Ok(Self { cfg, spec, env, expert, learner, state, composer, out_dir })
    }

    /// The env's declaration.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The environment.
    pub fn env(&self) -> &E {
        &self.env
    }

    /// The environment, mutably (e.g. for evaluation).
    pub fn env_mut(&mut self) -> &mut E {
        &mut self.env
    }

    /// Output directory, if any.
    pub fn out_dir(&self) -> Option<&Path> {
        self.out_dir.as_deref()
    }

    /// Trains `iterations` more iterations; logs each and checkpoints every `save_every`
    /// (and at the end) when an output directory is set. Returns the logs.
    pub fn train(&mut self, iterations: usize) -> Result<Vec<IterationLog>, LearnError> {
        self.train_until(iterations, None)
    }

    /// As [`Runner::train`], but stops after the first iteration that ends past `deadline`
    /// (a wall-clock budget), checkpointing where it stopped.
    pub fn train_until(
        &mut self,
        iterations: usize,
        deadline: Option<std::time::Instant>,
    ) -> Result<Vec<IterationLog>, LearnError> {
        train_loop(self, iterations, deadline)
    }

    /// Normalised copies of the current observations (updating the normalizers when `update`).
    fn normalized(&mut self, update: bool) -> (Matrix, Matrix) {
        let (mut a, mut c) = (self.state.obs.actor.clone(), self.state.obs.critic.clone());
        if let Some(nrm) = &mut self.state.actor_norm {
            if update {
                nrm.update(&a);
            }
            nrm.apply(&mut a);
        }
        if let Some(nrm) = &mut self.state.critic_norm {
            if update {
                nrm.update(&c);
            }
            nrm.apply(&mut c);
        }
        (a, c)
    }

    /// One iteration: rollout, advantages, update.
    fn iterate(&mut self) -> Result<IterationLog, LearnError> {
        let t0 = Instant::now();
        let (batch, mut stats) = self.rollout()?;
        if let (Some(r), Some(amp)) = (&mut self.state.replay, &batch.amp) {
            r.push(amp, &batch.amp_valid);
        }
        let expert = self.expert.as_deref_mut();
        let tu = Instant::now();
        let update = self.learner.update(
            &self.cfg,
            &batch,
            expert,
            self.state.replay.as_ref(),
            &mut self.state.rng,
        )?;
        let update_s = tu.elapsed().as_secs_f64();
        // The discriminator's share of the update: measured when it runs in its own phase,
        // else (shared minibatch loop) not separable and counted with the learner.
        stats.timer.learner += update_s - update.disc_seconds;
        stats.timer.discriminator += update.disc_seconds;
        let wall = t0.elapsed().as_secs_f64().max(1e-9);
        let steps = batch.len() as u64;
        self.state.env_steps += steps;
        let iteration = self.state.iteration;
        self.state.iteration += 1;
        let samples = batch.len().max(1) as f64;
        let names = |v: &[f64], keys: Vec<&String>| {
            keys.into_iter().cloned().zip(v.iter().map(|x| x / samples)).collect::<BTreeMap<_, _>>()
        };
        let std = self.learner.ac.effective_std();
        let physics = self.env.take_physics_share().unwrap_or(1.0);
        Ok(IterationLog {
            iteration,
            env_steps: self.state.env_steps,
            env_steps_per_s: steps as f64 / wall,
            time_split: stats.timer.split(wall, physics),
            style_weight: self.cfg.reward.style.weight(iteration) as f64,
            reward_total: stats.reward_total / samples,
            reward_env: stats.reward_env / samples,
            reward_style: stats.reward_style / samples,
            episode_return: stats.episodes.return_sum / stats.episodes.count as f64,
            episode_length: stats.episodes.length_sum / stats.episodes.count as f64,
            episodes: stats.episodes.count,
            success_rate: stats.episodes.success_rate(),
            success_episodes: stats.episodes.graded,
            blowups: stats.episodes.blowups,
            reward_terms: names(&stats.terms, self.spec.reward_terms.iter().map(|t| &t.name).collect()),
            info: names(&stats.info, self.spec.info_names.iter().collect()),
            disc_logit_policy: stats.logit_policy / samples,
            disc_logit_expert: update.disc.logit_expert,
            disc_accuracy: update.disc.accuracy,
            disc_loss: update.disc.loss,
            grad_penalty: update.disc.penalty,
            policy_loss: update.surrogate,
            value_loss: update.value,
            q_mean: f64::NAN,
            entropy: update.entropy,
            l2c2_policy: update.l2c2_policy,
            l2c2_value: update.l2c2_value,
            kl: update.kl,
            learning_rate: self.learner.lr as f64,
            action_std: std.iter().map(|s| *s as f64).sum::<f64>() / std.len().max(1) as f64,
            grad_norm: update.grad_norm,
            nonfinite_env_values: stats.nonfinite,
            skipped_steps: update.skipped_steps,
            reference_action_weight: batch.reference_weight as f64,
            reference_action_share: batch.reference.as_ref().map_or(0.0, |l| {
                l.present.iter().filter(|p| **p).count() as f64 / l.present.len().max(1) as f64
            }),
            reference_action_mse: update.reference_action_mse,
        })
    }

    /// Collects `steps_per_env` steps from every env and prepares the PPO batch.
    fn rollout(&mut self) -> Result<(RolloutBatch, RolloutStats), LearnError> {
        self.env.set_training_progress(self.state.env_steps);
        let n = self.env.num_envs();
        let t_len = self.cfg.steps_per_env;
        let heads = self.learner.ac.heads();
        let na = self.spec.action_dim;
        let w_style = self.cfg.reward.style.weight(self.state.iteration);
        let (a_env, a_style) = self.composer.channel_coefs(w_style);
        let gamma = self.cfg.ppo.gamma;
        let amp_dim = self.spec.amp_obs.as_ref().map(|s| s.dim());
        let use_amp = self.learner.disc.is_some();
        let mut st = RolloutStats {
            terms: vec![0.0; self.spec.reward_terms.len()],
            info: vec![0.0; self.spec.info_names.len()],
            ..Default::default()
        };
        let mut actor_obs = Matrix::zeros((t_len + 1) * n, self.spec.actor_obs.dim());
        let mut critic_obs = Matrix::zeros((t_len + 1) * n, self.spec.critic_obs.dim());
        let mut actions = Matrix::zeros(t_len * n, na);
        let mut means = Matrix::zeros(t_len * n, na);
        let mut log_probs = Vec::with_capacity(t_len * n);
        let mut values = Matrix::zeros(t_len * n, heads);
        let mut rewards = Matrix::zeros(t_len * n, heads);
        let mut not_done = vec![0.0f32; t_len * n];
        let mut dones = vec![false; t_len * n];
        let mut amp = match (use_amp, amp_dim) {
            (true, Some(d)) => Some(Matrix::zeros(t_len * n, d)),
            _ => None,
        };
        let mut amp_valid = vec![false; t_len * n];
        let bc_weight = self.cfg.reference_actions.weight_at(self.state.iteration);
        let mut labels = (bc_weight > 0.0).then(|| ReferenceActions {
            actions: Matrix::zeros(t_len * n, na),
            present: vec![false; t_len * n],
        });
        for t in 0..t_len {
            if let (Some(l), Some(r)) = (&mut labels, &self.state.obs.reference_actions) {
                copy_rows(&mut l.actions, t * n, &r.actions);
                l.present[t * n..(t + 1) * n].copy_from_slice(&r.present);
            }
            let tl = Instant::now();
            let (ao, co) = self.normalized(true);
            let s = self.learner.ac.sample(&ao, &mut self.state.rng)?;
            let v = self.learner.ac.values(&co)?;
            st.timer.learner += tl.elapsed().as_secs_f64();
            let ts = Instant::now();
            let mut out = self.env.step(&s.actions).map_err(env_err("VecEnv::step"))?;
            st.timer.env_step += ts.elapsed().as_secs_f64();
            st.nonfinite += check_step(&self.spec, &mut out, n)?;
            let td = Instant::now();
            let (style, logits) = match (&self.learner.disc, &out.amp) {
                (Some(d), Some(w)) => d.style_rewards_masked(w, &out.amp_valid)?,
                _ => (vec![0.0; n], vec![0.0; n]),
            };
            st.timer.discriminator += td.elapsed().as_secs_f64();
            let tl = Instant::now();
            let boot = self.bootstrap_values(&out, &v)?;
            st.timer.learner += tl.elapsed().as_secs_f64();
            for e in 0..n {
                let i = t * n + e;
                let terms = out.rewards.row(e);
                let terminated = out.dones[e] && !out.timeouts[e];
                let r_env = self.composer.env_reward(terms, terminated);
                let total = a_env * r_env + a_style * style[e];
                let ch = rewards.row_mut(i);
                if heads == 2 {
                    ch[0] = r_env;
                    ch[1] = style[e];
                } else {
                    ch[0] = total;
                }
                if let Some(b) = boot.get(&e) {
                    ch.iter_mut().zip(b).for_each(|(r, v)| *r += gamma * v);
                }
                terms.iter().zip(&mut st.terms).for_each(|(r, s)| *s += *r as f64);
                out.info.row(e).iter().zip(&mut st.info).for_each(|(r, s)| *s += *r as f64);
                st.reward_total += total as f64;
                st.reward_env += r_env as f64;
                st.reward_style += style[e] as f64;
                st.logit_policy += logits[e] as f64;
                self.state.episode_return[e] += total;
                self.state.episode_length[e] += 1;
                dones[i] = out.dones[e];
                not_done[i] = if out.dones[e] { 0.0 } else { 1.0 };
                amp_valid[i] = out.amp_valid.get(e).copied().unwrap_or(false);
                if out.dones[e] {
                    st.episodes.finish(self.state.episode_return[e], self.state.episode_length[e]);
                    self.state.episode_return[e] = 0.0;
                    self.state.episode_length[e] = 0;
                }
            }
            out.episodes.iter().for_each(|ep| st.episodes.grade(ep));
            let rows = t * n..(t + 1) * n;
            copy_rows(&mut actor_obs, t * n, &ao);
            copy_rows(&mut critic_obs, t * n, &co);
            copy_rows(&mut actions, t * n, &s.actions);
            copy_rows(&mut means, t * n, &s.means);
            copy_rows(&mut values, t * n, &v);
            log_probs.extend_from_slice(&s.log_probs);
            if let (Some(buf), Some(w)) = (&mut amp, &out.amp) {
                copy_rows(buf, rows.start, w);
            }
            self.state.obs = out.obs;
        }
        let tl = Instant::now();
        let (ao, co) = self.normalized(false);
        let last_values = self.learner.ac.values(&co)?;
        copy_rows(&mut actor_obs, t_len * n, &ao);
        copy_rows(&mut critic_obs, t_len * n, &co);
        let mut returns = Matrix::zeros(t_len * n, heads);
        let mut advantages = vec![0.0f32; t_len * n];
        for h in 0..heads {
            let col = |m: &Matrix| m.data.iter().skip(h).step_by(heads).copied().collect::<Vec<f32>>();
            let g =
                gae(&col(&rewards), &col(&values), &col(&last_values), &dones, n, gamma, self.cfg.ppo.lambda);
            let coef = if heads == 2 { [a_env, a_style][h] } else { 1.0 };
            for (i, (adv, ret)) in advantages.iter_mut().zip(&g.returns).enumerate() {
                returns.data[i * heads + h] = *ret;
                *adv += coef * g.advantages[i];
            }
        }
        if self.cfg.ppo.normalize_advantages {
            normalize(&mut advantages);
        }
        st.timer.learner += tl.elapsed().as_secs_f64();
        let batch = RolloutBatch {
            num_envs: n,
            actor_obs,
            critic_obs,
            not_done,
            actions,
            means,
            std: self.learner.ac.effective_std(),
            log_probs,
            values,
            returns,
            advantages,
            amp,
            amp_valid,
            reference: labels,
            reference_weight: bc_weight,
        };
        Ok((batch, st))
    }

    /// Values per head used to bootstrap the time-outs of this step, by env index.
    fn bootstrap_values(
        &self,
        out: &StepOut,
        current: &Matrix,
    ) -> Result<BTreeMap<usize, Vec<f32>>, LearnError> {
        let heads = current.cols;
        let timed_out: Vec<usize> = (0..out.timeouts.len()).filter(|&e| out.timeouts[e]).collect();
        if timed_out.is_empty() {
            return Ok(BTreeMap::new());
        }
        match self.cfg.ppo.bootstrap {
            Bootstrap::CurrentValue => Ok(timed_out.iter().map(|&e| (e, current.row(e).to_vec())).collect()),
            Bootstrap::TerminalObs => {
                let dim = self.spec.critic_obs.dim();
                let mut m = Matrix::zeros(timed_out.len(), dim);
                for (k, &e) in timed_out.iter().enumerate() {
                    let obs =
                        out.terminal_obs.iter().find(|t| t.env == e).map(|t| &t.critic).ok_or_else(|| {
                            LearnError::Env(format!(
                                "VecEnv::step: env {e} timed out but no terminal critic observation was given"
                            ))
                        })?;
                    if obs.len() != dim {
                        return Err(LearnError::Shape {
                            what: format!("terminal critic obs of env {e}"),
                            expected: format!("{dim} values"),
                            got: format!("{}", obs.len()),
                        });
                    }
                    m.row_mut(k).copy_from_slice(obs);
                }
                if let Some(nrm) = &self.state.critic_norm {
                    nrm.apply(&mut m);
                }
                let v = self.learner.ac.values(&m)?;
                Ok(timed_out
                    .iter()
                    .enumerate()
                    .map(|(k, &e)| (e, v.data[k * heads..(k + 1) * heads].to_vec()))
                    .collect())
            }
        }
    }
}

/// Checks the shapes of a step and replaces non-finite values by 0; returns how many.
pub(crate) fn check_step(spec: &EnvSpec, out: &mut StepOut, n: usize) -> Result<u64, LearnError> {
    check_obs(&out.obs, spec, n, "VecEnv::step")?;
    let what = "VecEnv::step";
    out.rewards.expect_cols(spec.reward_terms.len(), &format!("{what} rewards"))?;
    out.info.expect_cols(spec.info_names.len(), &format!("{what} info"))?;
    if out.rewards.rows != n || out.dones.len() != n || out.timeouts.len() != n || out.info.rows != n {
        return Err(LearnError::Shape {
            what: format!("{what} rewards/dones/timeouts/info"),
            expected: format!("{n} rows each"),
            got: format!(
                "{} / {} / {} / {}",
                out.rewards.rows,
                out.dones.len(),
                out.timeouts.len(),
                out.info.rows
            ),
        });
    }
    if let Some(a) = &out.amp {
        a.expect_cols(spec.amp_obs.as_ref().map_or(0, |s| s.dim()), &format!("{what} AMP windows"))?;
    }
    let mut bad = 0u64;
    let mut fix = |m: &mut Matrix| {
        for v in m.data.iter_mut().filter(|v| !v.is_finite()) {
            *v = 0.0;
            bad += 1;
        }
    };
    fix(&mut out.obs.actor);
    fix(&mut out.obs.critic);
    fix(&mut out.rewards);
    if bad > 0 {
        tracing::warn!(bad, "non-finite values from the env replaced by 0");
    }
    Ok(bad)
}

fn check_obs(obs: &Observations, spec: &EnvSpec, n: usize, what: &str) -> Result<(), LearnError> {
    obs.actor.expect_cols(spec.actor_obs.dim(), &format!("{what} actor observations"))?;
    obs.critic.expect_cols(spec.critic_obs.dim(), &format!("{what} critic observations"))?;
    if obs.actor.rows != n || obs.critic.rows != n {
        return Err(LearnError::Shape {
            what: format!("{what} observations"),
            expected: format!("{n} rows"),
            got: format!("{} / {}", obs.actor.rows, obs.critic.rows),
        });
    }
    if let Some(r) = &obs.reference_actions {
        r.actions.expect_cols(spec.action_dim, &format!("{what} reference actions"))?;
        if r.actions.rows != n || r.present.len() != n {
            return Err(LearnError::Shape {
                what: format!("{what} reference actions / present flags"),
                expected: format!("{n} rows each"),
                got: format!("{} / {}", r.actions.rows, r.present.len()),
            });
        }
    }
    Ok(())
}

fn copy_rows(dst: &mut Matrix, first_row: usize, src: &Matrix) {
    let c = dst.cols;
    dst.data[first_row * c..(first_row + src.rows) * c].copy_from_slice(&src.data);
}
