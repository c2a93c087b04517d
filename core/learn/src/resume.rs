//! Saving a [`Runner`] to a checkpoint and resuming it bit-exactly.
//!
//! A checkpoint holds the config (TOML), the env declaration with its observation schemas
//! (JSON), the networks, every optimizer moment, the learning rate, the normalizers, the
//! replay buffer, the learner's RNG position, the running episode statistics, the current
//! observations and the env state from [`VecEnv::save_state`]. An env that cannot save its
//! state ([`EnvError::StateUnsupported`]) is re-initialised with `reset(seed + iteration)` on
//! resume: training continues correctly but not bit-identically.
//!
//! A resume continues with the checkpoint's config, or with the caller's current config where
//! only what [`RESUME_MUTABLE`] names differs (a later curriculum stage: other reward weights,
//! learning rates); see [`resumed_config`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::checkpoint::{Reader, Writer};
use crate::config::LearnConfig;
use crate::discriminator::{Discriminator, ReplayBuffer};
use crate::env::{EnvError, EnvSpec, ExpertSource, Observations, VecEnv};
use crate::error::LearnError;
use crate::inference::{
    ActionHead, InferencePolicy, expect_kind, kind, read_mlp, read_norm, write_mlp, write_norm,
};
use crate::policy::ActorCritic;
use crate::ppo::{Learner, Optimizers};
use crate::runner::{RunState, Runner};

impl<E: VecEnv> Runner<E> {
    /// Writes a checkpoint atomically (temporary file, then rename).
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), LearnError> {
        let mut w = Writer::default();
        w.str(kind::PPO_CHECKPOINT);
        w.str(&self.cfg.to_toml());
        w.str(&serde_json::to_string(self.spec()).unwrap_or_default());
        let s = &self.state;
        w.u64(s.iteration as u64);
        w.u64(s.env_steps);
        let l = &self.learner;
        w.f32(l.lr);
        write_mlp(&mut w, &l.ac.actor);
        w.f32s(&l.ac.std);
        write_mlp(&mut w, &l.ac.critic);
        match &l.disc {
            None => w.u64(0),
            Some(d) => {
                w.u64(1);
                write_mlp(&mut w, &d.net);
            }
        }
        for a in [&l.opt.actor, &l.opt.std, &l.opt.critic, &l.opt.disc_trunk, &l.opt.disc_head] {
            w.adam(a);
        }
        w.rng(&s.rng);
        w.matrix(&s.obs.actor);
        w.matrix(&s.obs.critic);
        write_norm(&mut w, &s.actor_norm);
        write_norm(&mut w, &s.critic_norm);
        match &s.replay {
            None => w.u64(0),
            Some(r) => {
                w.u64(1);
                w.u64(r.capacity as u64);
                w.u64(r.dim as u64);
                w.f32s(&r.data);
                w.u64(r.len as u64);
                w.u64(r.next as u64);
            }
        }
        w.f32s(&s.episode_return);
        w.f64s(&s.episode_length.iter().map(|v| *v as f64).collect::<Vec<_>>());
        write_env_state(&mut w, self.env())?;
        w.write_atomic(path)
    }

    /// Resumes from a checkpoint with the given env (of the same declaration) and expert source,
    /// continuing with `current` instead of the checkpoint's config when given (checked by
    /// [`resumed_config`]).
    pub fn resume(
        path: &Path,
        current: Option<LearnConfig>,
        mut env: E,
        expert: Option<Box<dyn ExpertSource>>,
        out_dir: Option<PathBuf>,
    ) -> Result<Self, LearnError> {
        let ck = Checkpoint::load(path)?;
        check_spec(path, &ck.spec, &env.spec())?;
        let mut state = ck.state;
        if let Some(obs) = restore_env(&mut env, ck.env_state.as_deref(), ck.cfg.seed, state.iteration)? {
            state.obs = obs;
        }
        let cfg = resumed_config(path, ck.cfg, current)?;
        Runner::from_parts(cfg, env, expert, ck.learner, state, out_dir)
    }

    /// A fresh run of `cfg` (iteration 0, its seed, fresh optimizer moments and learning rate)
    /// whose actor, critic, discriminator and observation normalizers start from the PPO
    /// checkpoint at `path`: a later stage that changes what [`Runner::resume`] must keep
    /// (reward terms, the env's declaration of them). The checkpoint's observation, action and
    /// discriminator layouts and its network shapes (`learn.networks`, `learn.amp.hidden`) must
    /// equal the run's; the error names what differs.
    pub fn warm_start(
        path: &Path,
        cfg: LearnConfig,
        env: E,
        expert: Option<Box<dyn ExpertSource>>,
        out_dir: Option<PathBuf>,
    ) -> Result<Self, LearnError> {
        let ck = Checkpoint::load(path)?;
        let bad = |m: String| LearnError::Checkpoint { path: path.to_path_buf(), message: m };
        let differ = ck.spec.layout_differences(&env.spec());
        if !differ.is_empty() {
            return Err(bad(format!(
                "cannot warm-start: the run's {} differ from the checkpoint's",
                differ.join(", ")
            )));
        }
        if ck.cfg.networks != cfg.networks {
            return Err(bad(format!(
                "cannot warm-start: learn.networks differ (checkpoint {:?}, run {:?})",
                ck.cfg.networks, cfg.networks
            )));
        }
        if ck.cfg.amp.hidden != cfg.amp.hidden {
            return Err(bad(format!(
                "cannot warm-start: learn.amp.hidden differs (checkpoint {:?}, run {:?})",
                ck.cfg.amp.hidden, cfg.amp.hidden
            )));
        }
        let mut runner = Runner::new(cfg, env, expert, out_dir)?;
        runner.learner.ac = ck.learner.ac;
        runner.learner.disc = ck.learner.disc;
        runner.state.actor_norm = ck.state.actor_norm;
        runner.state.critic_norm = ck.state.critic_norm;
        Ok(runner)
    }
}

/// Keys of the learn config (dotted, with their sub-keys) that a resumed run may change: how
/// rewards are composed and how fast the learners step. Every other key shapes what the
/// checkpoint holds (networks, buffers, batch layout, seed) and must equal the checkpoint's.
pub const RESUME_MUTABLE: &[&str] = &[
    "iterations",
    "save_every",
    "reward",
    "ppo",
    "l2c2",
    "amp.learning_rate",
    "amp.updates_per_iteration",
    "amp.batch_size",
    "amp.logit_reg",
    "amp.grad_penalty",
    "amp.weight_decay_trunk",
    "amp.weight_decay_head",
];

/// The config a resumed run continues with: the checkpoint's (`saved`) without `current`;
/// with it, `current`, provided every key outside [`RESUME_MUTABLE`] equals the checkpoint's.
/// The error names each such key with both values; each changed mutable key is logged.
pub fn resumed_config(
    path: &Path,
    saved: LearnConfig,
    current: Option<LearnConfig>,
) -> Result<LearnConfig, LearnError> {
    let Some(current) = current else { return Ok(saved) };
    let flat = |cfg: &LearnConfig| {
        flat_config(cfg).map_err(|e| LearnError::Checkpoint {
            path: path.to_path_buf(),
            message: format!("cannot compare the run's config with the checkpoint's: {e}"),
        })
    };
    let (old, new) = (flat(&saved)?, flat(&current)?);
    let keys: BTreeSet<&String> = old.keys().chain(new.keys()).collect();
    let show = |v: Option<&toml::Value>| v.map_or_else(|| "(absent)".to_string(), |v| v.to_string());
    let (mut fixed, mut changed) = (Vec::new(), Vec::new());
    for key in keys {
        let (a, b) = (old.get(key), new.get(key));
        if a == b {
            continue;
        }
        let line = format!("learn.{key}: checkpoint {}, now {}", show(a), show(b));
        let mutable = RESUME_MUTABLE
            .iter()
            .any(|p| key == p || key.strip_prefix(p).is_some_and(|r| r.starts_with('.')));
        if mutable { changed.push(line) } else { fixed.push(line) }
    }
    if !fixed.is_empty() {
        return Err(LearnError::Checkpoint {
            path: path.to_path_buf(),
            message: format!(
                "the run's config differs from the checkpoint's where its saved state depends on it: {}",
                fixed.join("; ")
            ),
        });
    }
    current.validate()?;
    for change in &changed {
        tracing::warn!(%change, "resuming with a changed setting");
    }
    Ok(current)
}

/// `cfg` as dotted keys and leaf values (arrays are leaves).
fn flat_config(cfg: &LearnConfig) -> Result<BTreeMap<String, toml::Value>, toml::ser::Error> {
    fn walk(prefix: &str, table: &toml::Table, out: &mut BTreeMap<String, toml::Value>) {
        for (k, v) in table {
            let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            match v {
                toml::Value::Table(t) => walk(&key, t, out),
                leaf => {
                    out.insert(key, leaf.clone());
                }
            }
        }
    }
    let mut out = BTreeMap::new();
    if let toml::Value::Table(t) = toml::Value::try_from(cfg)? {
        walk("", &t, &mut out);
    }
    Ok(out)
}

/// Appends the env's saved state (a flag, then the bytes) to a checkpoint; an env that cannot
/// save gets the flag 0 and a warning.
pub(crate) fn write_env_state<E: VecEnv>(w: &mut Writer, env: &E) -> Result<(), LearnError> {
    match env.save_state() {
        Ok(bytes) => {
            w.u64(1);
            w.bytes(&bytes);
        }
        Err(EnvError::StateUnsupported(why)) => {
            tracing::warn!(%why, "env state not saved: a resume re-initialises the envs");
            w.u64(0);
        }
        Err(e) => return Err(LearnError::Env(format!("VecEnv::save_state: {e}"))),
    }
    Ok(())
}

/// Reads what [`write_env_state`] wrote.
pub(crate) fn read_env_state(r: &mut Reader<'_>) -> Result<Option<Vec<u8>>, LearnError> {
    Ok(match r.u64("env state flag")? {
        0 => None,
        _ => Some(r.bytes("env state")?),
    })
}

/// Puts a resumed env where the checkpoint left it: its saved state, or — for an env that
/// cannot save one — a fresh reset with `seed + iteration`, whose observations are returned.
pub(crate) fn restore_env<E: VecEnv>(
    env: &mut E,
    saved: Option<&[u8]>,
    seed: u64,
    iteration: usize,
) -> Result<Option<Observations>, LearnError> {
    match saved {
        None => {
            tracing::warn!("checkpoint has no env state: re-initialising the envs (resume is not bit-exact)");
            let obs = env
                .reset(seed.wrapping_add(iteration as u64))
                .map_err(|e| LearnError::Env(format!("VecEnv::reset: {e}")))?;
            Ok(Some(obs))
        }
        Some(bytes) => {
            env.load_state(bytes).map_err(|e| LearnError::Env(format!("VecEnv::load_state: {e}")))?;
            Ok(None)
        }
    }
}

/// Fails unless a checkpoint was saved for the env it is resumed with.
pub(crate) fn check_spec(path: &Path, saved: &EnvSpec, env: &EnvSpec) -> Result<(), LearnError> {
    if saved != env {
        return Err(LearnError::Checkpoint {
            path: path.to_path_buf(),
            message: format!(
                "saved for a different env declaration (observation schemas, actions or reward terms differ): saved {saved:?}, env {env:?}"
            ),
        });
    }
    Ok(())
}

/// Everything a checkpoint holds, readable without an environment (evaluation, deployment,
/// inspection).
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// The run's configuration.
    pub cfg: LearnConfig,
    /// The env declaration (observation schemas, actions, reward terms).
    pub spec: EnvSpec,
    /// Networks, optimizer states, learning rate.
    pub learner: Learner,
    /// Run state (iteration, RNG, observations, normalizers, replay, episode statistics).
    pub state: RunState,
    /// The env's saved state, if it supports saving.
    pub env_state: Option<Vec<u8>>,
}

impl Checkpoint {
    /// Reads and verifies a checkpoint file.
    pub fn load(path: &Path) -> Result<Self, LearnError> {
        let mut r = Reader::open(path)?;
        expect_kind(&mut r, kind::PPO_CHECKPOINT, path)?;
        let bad = |m: String| LearnError::Checkpoint { path: path.to_path_buf(), message: m };
        let cfg = LearnConfig::from_toml_str(&r.str("config")?, &format!("{} (config)", path.display()))?;
        let spec: EnvSpec =
            serde_json::from_str(&r.str("env spec")?).map_err(|e| bad(format!("field `env spec`: {e}")))?;
        let iteration = r.u64("iteration")? as usize;
        let env_steps = r.u64("env_steps")?;
        let lr = r.f32("learning rate")?;
        let actor = read_mlp(&mut r, "actor", path)?;
        let std = r.f32s("action std")?;
        let critic = read_mlp(&mut r, "critic", path)?;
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
        let head = disc.as_ref().map_or(0, |d| d.net.head_range().len());
        let opt = Optimizers {
            actor: r.adam("adam actor", actor.num_params())?,
            std: r.adam("adam std", std.len())?,
            critic: r.adam("adam critic", critic.num_params())?,
            disc_trunk: r.adam("adam disc trunk", dp - head)?,
            disc_head: r.adam("adam disc head", head)?,
        };
        let rng = r.rng("rng")?;
        let obs = Observations {
            actor: r.matrix("obs actor")?,
            critic: r.matrix("obs critic")?,
            reference_actions: None,
        };
        let actor_norm = read_norm(&mut r, "actor normalizer")?;
        let critic_norm = read_norm(&mut r, "critic normalizer")?;
        let replay = match r.u64("replay flag")? {
            0 => None,
            _ => {
                let (capacity, dim) = (r.u64("replay")? as usize, r.u64("replay")? as usize);
                let data = r.f32s("replay")?;
                let (len, next) = (r.u64("replay")? as usize, r.u64("replay")? as usize);
                if data.len() != capacity * dim || len > capacity || next >= capacity.max(1) {
                    return Err(bad("field `replay`: inconsistent sizes".into()));
                }
                Some(ReplayBuffer { capacity, dim, data, len, next })
            }
        };
        let episode_return = r.f32s("episode returns")?;
        let episode_length = r.f64s("episode lengths")?.into_iter().map(|v| v as u64).collect();
        let env_state = read_env_state(&mut r)?;
        r.finish()?;
        let learner = Learner { ac: ActorCritic { actor, std, critic }, disc, opt, lr };
        let state = RunState {
            iteration,
            env_steps,
            rng,
            obs,
            actor_norm,
            critic_norm,
            replay,
            episode_return,
            episode_length,
        };
        Ok(Self { cfg, spec, learner, state, env_state })
    }

    /// The inference-only part: actor (its mean is the action) and actor normalizer.
    pub fn inference_policy(&self) -> InferencePolicy {
        gaussian_mean_policy(&self.spec, &self.cfg, &self.learner, &self.state)
    }
}

impl<E: VecEnv> Runner<E> {
    /// The current policy, inference only (see [`Checkpoint::inference_policy`]).
    pub fn inference_policy(&self) -> InferencePolicy {
        gaussian_mean_policy(self.spec(), &self.cfg, &self.learner, &self.state)
    }
}

/// PPO's deterministic policy: the Gaussian's mean, with the actor normalizer.
fn gaussian_mean_policy(
    spec: &EnvSpec,
    cfg: &LearnConfig,
    learner: &Learner,
    state: &RunState,
) -> InferencePolicy {
    InferencePolicy {
        spec: spec.clone(),
        config: cfg.to_toml(),
        actor: learner.ac.actor.clone(),
        normalizer: state.actor_norm.clone(),
        head: ActionHead::Linear,
        iteration: state.iteration,
        env_steps: state.env_steps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_resume_may_change_rewards_and_rates_but_not_what_shapes_the_saved_state() {
        let path = Path::new("run/model_10.ckpt");
        let saved = LearnConfig::default();
        assert_eq!(resumed_config(path, saved.clone(), None).unwrap(), saved);

        let mut stage2 = saved.clone();
        stage2.reward.task_weight = 4.0;
        stage2.reward.weights.insert("loco".into(), 0.08);
        stage2.ppo.desired_kl = 0.02;
        assert_eq!(resumed_config(path, saved.clone(), Some(stage2.clone())).unwrap(), stage2);

        let mut wider = stage2;
        wider.networks.actor_hidden = vec![64];
        wider.amp.replay_capacity = 7;
        let e = resumed_config(path, saved, Some(wider)).unwrap_err().to_string();
        assert!(e.contains("model_10.ckpt"), "{e}");
        assert!(e.contains("learn.networks.actor_hidden: checkpoint [") && e.contains("now [64]"), "{e}");
        assert!(e.contains("learn.amp.replay_capacity"), "{e}");
        assert!(!e.contains("task_weight") && !e.contains("desired_kl"), "mutable keys reported: {e}");
    }
}
