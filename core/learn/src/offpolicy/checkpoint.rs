//! Off-policy checkpoints: everything but the replay buffer in `model_<iteration>.ckpt`
//! (config, env declaration, actor, critics and their targets, discriminator, every optimizer
//! moment, normalizers, exploration σ, update credits, the RNG position, current observations,
//! running episode statistics), and the buffer in `replay.bin` beside the final checkpoint.
//! Resuming with the buffer of the same iteration is bit-exact for an env that saves its
//! state; without it training restarts from an empty buffer (logged).

use std::path::{Path, PathBuf};

use crate::checkpoint::{Reader, Writer};
use crate::config::LearnConfig;
use crate::discriminator::Discriminator;
use crate::env::{EnvSpec, ExpertSource, Observations, VecEnv};
use crate::error::LearnError;
use crate::inference::{
    ActionHead, InferencePolicy, expect_kind, kind, read_mlp, read_norm, write_mlp, write_norm,
};
use crate::resume::{check_spec, read_env_state, restore_env, write_env_state};

use super::critic::{TwinCritic, ValueHead};
use super::learner::{OffPolicyLearner, OffPolicyOptimizers};
use super::replay::Transitions;
use super::runner::{OffPolicyRunner, OffPolicyState, action_range};

/// Everything an off-policy checkpoint holds.
#[derive(Clone, Debug)]
pub struct OffPolicyCheckpoint {
    /// The run's configuration.
    pub cfg: LearnConfig,
    /// The env declaration.
    pub spec: EnvSpec,
    /// Networks and optimizers.
    pub learner: OffPolicyLearner,
    /// Run state.
    pub state: OffPolicyState,
    /// The env's saved state, if it supports saving.
    pub env_state: Option<Vec<u8>>,
}

impl<E: VecEnv> OffPolicyRunner<E> {
    /// Writes a checkpoint atomically (temporary file, then rename).
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), LearnError> {
        let mut w = Writer::default();
        w.str(kind::OFF_POLICY_CHECKPOINT);
        w.str(&self.cfg.to_toml());
        w.str(&serde_json::to_string(self.spec()).unwrap_or_default());
        let (s, l) = (&self.state, &self.learner);
        w.u64(s.iteration as u64);
        w.u64(s.env_steps);
        for m in [&l.actor, &l.actor_target, &l.critics.online[0], &l.critics.online[1]] {
            write_mlp(&mut w, m);
        }
        for m in &l.critics.target {
            write_mlp(&mut w, m);
        }
        match &l.disc {
            None => w.u64(0),
            Some(d) => {
                w.u64(1);
                write_mlp(&mut w, &d.net);
            }
        }
        for a in [&l.opt.actor, &l.opt.critics[0], &l.opt.critics[1], &l.opt.disc_trunk, &l.opt.disc_head] {
            w.adam(a);
        }
        w.u64(l.critic_steps);
        w.rng(&s.rng);
        w.matrix(&s.obs.actor);
        w.matrix(&s.obs.critic);
        write_norm(&mut w, &s.actor_norm);
        write_norm(&mut w, &s.critic_norm);
        w.f32s(&s.explore_std);
        w.f32s(&[s.update_credit, s.disc_credit]);
        w.f32s(&s.episode_return);
        w.f64s(&s.episode_length.iter().map(|v| *v as f64).collect::<Vec<_>>());
        write_env_state(&mut w, self.env())?;
        w.write_atomic(path)
    }

    /// Writes the replay buffer (tagged with the iteration) atomically.
    pub fn save_buffer(&self, path: &Path) -> Result<(), LearnError> {
        let mut w = Writer::default();
        w.str(kind::REPLAY);
        w.u64(self.state.iteration as u64);
        self.buffer.write(&mut w);
        w.write_atomic(path)
    }

    /// The current policy, inference only.
    pub fn inference_policy(&self) -> InferencePolicy {
        squashed_policy(self.spec(), &self.cfg, &self.learner, &self.state)
    }

    /// Resumes from a checkpoint, continuing with `current` instead of the checkpoint's config
    /// when given (checked by [`crate::resume::resumed_config`]); the buffer is read from
    /// `replay.bin` beside it when that holds the same iteration, else the run continues from an
    /// empty buffer.
    pub fn resume(
        path: &Path,
        current: Option<LearnConfig>,
        mut env: E,
        expert: Option<Box<dyn ExpertSource>>,
        out_dir: Option<PathBuf>,
    ) -> Result<Self, LearnError> {
        let ck = OffPolicyCheckpoint::load(path)?;
        check_spec(path, &ck.spec, &env.spec())?;
        let mut state = ck.state;
        if let Some(obs) = restore_env(&mut env, ck.env_state.as_deref(), ck.cfg.seed, state.iteration)? {
            state.obs = obs;
        }
        let replay_path = path.with_file_name(super::REPLAY_FILE);
        let buffer = match read_buffer(&replay_path, state.iteration) {
            Ok(b) => b,
            Err(why) => {
                tracing::warn!(%why, "resuming with an empty replay buffer (not bit-exact)");
                let spec = env.spec();
                let layout = super::replay::RowLayout {
                    actor: spec.actor_obs.dim(),
                    critic: spec.critic_obs.dim(),
                    action: spec.action_dim,
                    terms: spec.reward_terms.len(),
                    amp: if ck.learner.disc.is_some() {
                        spec.amp_obs.as_ref().map_or(0, |s| s.dim())
                    } else {
                        0
                    },
                };
                let op = &ck.cfg.off_policy;
                Transitions::with_memory(layout, env.num_envs(), op.buffer_mib, op.n_step + 2)
            }
        };
        let cfg = crate::resume::resumed_config(path, ck.cfg, current)?;
        OffPolicyRunner::from_parts(cfg, env, expert, ck.learner, state, buffer, out_dir)
    }
}

fn read_buffer(path: &Path, iteration: usize) -> Result<Transitions, String> {
    if !path.is_file() {
        return Err(format!("{} does not exist", path.display()));
    }
    let mut r = Reader::open(path).map_err(|e| e.to_string())?;
    expect_kind(&mut r, kind::REPLAY, path).map_err(|e| e.to_string())?;
    let saved = r.u64("iteration").map_err(|e| e.to_string())? as usize;
    if saved != iteration {
        return Err(format!("{} holds iteration {saved}, the checkpoint {iteration}", path.display()));
    }
    let t = Transitions::read(&mut r).map_err(|e| e.to_string())?;
    r.finish().map_err(|e| e.to_string())?;
    Ok(t)
}

fn squashed_policy(
    spec: &EnvSpec,
    cfg: &LearnConfig,
    l: &OffPolicyLearner,
    s: &OffPolicyState,
) -> InferencePolicy {
    let (low, high) = action_range(spec, cfg.off_policy.action_limit);
    InferencePolicy {
        spec: spec.clone(),
        config: cfg.to_toml(),
        actor: l.actor.clone(),
        normalizer: s.actor_norm.clone(),
        head: ActionHead::Squashed { low, high },
        iteration: s.iteration,
        env_steps: s.env_steps,
    }
}

impl OffPolicyCheckpoint {
    /// Reads and verifies a checkpoint file.
    pub fn load(path: &Path) -> Result<Self, LearnError> {
        let mut r = Reader::open(path)?;
        expect_kind(&mut r, kind::OFF_POLICY_CHECKPOINT, path)?;
        let bad = |m: String| LearnError::Checkpoint { path: path.to_path_buf(), message: m };
        let cfg = LearnConfig::from_toml_str(&r.str("config")?, &format!("{} (config)", path.display()))?;
        let spec: EnvSpec =
            serde_json::from_str(&r.str("env spec")?).map_err(|e| bad(format!("field `env spec`: {e}")))?;
        let iteration = r.u64("iteration")? as usize;
        let env_steps = r.u64("env_steps")?;
        let actor = read_mlp(&mut r, "actor", path)?;
        let actor_target = read_mlp(&mut r, "actor target", path)?;
        let q = [read_mlp(&mut r, "critic 1", path)?, read_mlp(&mut r, "critic 2", path)?];
        let qt = [read_mlp(&mut r, "critic 1 target", path)?, read_mlp(&mut r, "critic 2 target", path)?];
        let disc = match r.u64("discriminator flag")? {
            0 => None,
            _ => Some(Discriminator {
                net: read_mlp(&mut r, "discriminator", path)?,
                objective: cfg.amp.objective,
                grad_penalty: cfg.amp.grad_penalty,
                logit_reg: cfg.amp.logit_reg,
            }),
        };
        let dp = disc.as_ref().map_or(0, |d| d.net.num_params());
        let head_len = disc.as_ref().map_or(0, |d| d.net.head_range().len());
        let opt = OffPolicyOptimizers {
            actor: r.adam("adam actor", actor.num_params())?,
            critics: [
                r.adam("adam critic 1", q[0].num_params())?,
                r.adam("adam critic 2", q[1].num_params())?,
            ],
            disc_trunk: r.adam("adam disc trunk", dp - head_len)?,
            disc_head: r.adam("adam disc head", head_len)?,
        };
        let critic_steps = r.u64("critic steps")?;
        let rng = r.rng("rng")?;
        let obs = Observations {
            actor: r.matrix("obs actor")?,
            critic: r.matrix("obs critic")?,
            reference_actions: None,
        };
        let actor_norm = read_norm(&mut r, "actor normalizer")?;
        let critic_norm = read_norm(&mut r, "critic normalizer")?;
        let explore_std = r.f32s("exploration std")?;
        let credits = r.f32s("update credits")?;
        let [update_credit, disc_credit] = credits[..] else {
            return Err(bad(format!("field `update credits`: {} values, expected 2", credits.len())));
        };
        let episode_return = r.f32s("episode returns")?;
        let episode_length = r.f64s("episode lengths")?.into_iter().map(|v| v as u64).collect();
        let env_state = read_env_state(&mut r)?;
        r.finish()?;
        let learner = OffPolicyLearner {
            actor,
            actor_target,
            critics: TwinCritic { online: q, target: qt },
            head: ValueHead::new(&cfg.off_policy.head),
            disc,
            opt,
            critic_steps,
        };
        let state = OffPolicyState {
            iteration,
            env_steps,
            rng,
            obs,
            actor_norm,
            critic_norm,
            explore_std,
            update_credit,
            disc_credit,
            episode_return,
            episode_length,
        };
        Ok(Self { cfg, spec, learner, state, env_state })
    }

    /// The inference-only part: the squashed actor and its normalizer.
    pub fn inference_policy(&self) -> InferencePolicy {
        squashed_policy(&self.spec, &self.cfg, &self.learner, &self.state)
    }
}
