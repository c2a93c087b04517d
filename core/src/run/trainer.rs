//! Either learner over the task environment: [`Trainer`] picks PPO or the off-policy runner by
//! `learn.algorithm` and gives training, benchmarks and exports one interface.

use crate::env::TaskVecEnv;
use physhsi_learn::config::{Algorithm, LearnConfig};
use physhsi_learn::env::ExpertSource;
use physhsi_learn::inference::{InferencePolicy, kind};
use physhsi_learn::logger::IterationLog;
use physhsi_learn::offpolicy::OffPolicyRunner;
use physhsi_learn::runner::Runner;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A training run with the learner its config names.
pub enum Trainer {
    /// PPO + AMP.
    Ppo(Box<Runner<TaskVecEnv>>),
    /// Off-policy AMP.
    OffPolicy(Box<OffPolicyRunner<TaskVecEnv>>),
}

impl Trainer {
    /// A fresh run of the learner `cfg.algorithm` names.
    pub fn new(
        cfg: LearnConfig,
        env: TaskVecEnv,
        expert: Option<Box<dyn ExpertSource>>,
        out_dir: Option<PathBuf>,
    ) -> anyhow::Result<Self> {
        Ok(match cfg.algorithm {
            Algorithm::Ppo => Trainer::Ppo(Box::new(Runner::new(cfg, env, expert, out_dir)?)),
            Algorithm::OffPolicy => {
                Trainer::OffPolicy(Box::new(OffPolicyRunner::new(cfg, env, expert, out_dir)?))
            }
        })
    }

    /// Resumes from a checkpoint of either learner (the file says which), with the checkpoint's
    /// config or, when given, `current` (which may differ from it only in the keys
    /// `physhsi_learn::resume::RESUME_MUTABLE` names).
    pub fn resume(
        checkpoint: &Path,
        current: Option<LearnConfig>,
        env: TaskVecEnv,
        expert: Option<Box<dyn ExpertSource>>,
        out_dir: Option<PathBuf>,
    ) -> anyhow::Result<Self> {
        let mut r = physhsi_learn::checkpoint::Reader::open(checkpoint)?;
        Ok(match r.str("kind")?.as_str() {
            kind::PPO_CHECKPOINT => {
                Trainer::Ppo(Box::new(Runner::resume(checkpoint, current, env, expert, out_dir)?))
            }
            kind::OFF_POLICY_CHECKPOINT => Trainer::OffPolicy(Box::new(OffPolicyRunner::resume(
                checkpoint, current, env, expert, out_dir,
            )?)),
            other => anyhow::bail!("{}: holds a `{other}`, not a training checkpoint", checkpoint.display()),
        })
    }

    /// A fresh PPO run of `cfg` whose networks and normalizers start from the PPO checkpoint
    /// `checkpoint` (`physhsi_learn::runner::Runner::warm_start`): a stage whose reward terms
    /// differ from the checkpoint's.
    pub fn warm_start(
        checkpoint: &Path,
        cfg: LearnConfig,
        env: TaskVecEnv,
        expert: Option<Box<dyn ExpertSource>>,
        out_dir: Option<PathBuf>,
    ) -> anyhow::Result<Self> {
        anyhow::ensure!(
            cfg.algorithm == Algorithm::Ppo,
            "--warm-start: only PPO runs warm-start (learn.algorithm = {:?})",
            cfg.algorithm
        );
        Ok(Trainer::Ppo(Box::new(Runner::warm_start(checkpoint, cfg, env, expert, out_dir)?)))
    }

    /// Trains up to `iterations` more iterations, stopping after the first one past `deadline`.
    pub fn train_until(
        &mut self,
        iterations: usize,
        deadline: Option<Instant>,
    ) -> anyhow::Result<Vec<IterationLog>> {
        Ok(match self {
            Trainer::Ppo(r) => r.train_until(iterations, deadline)?,
            Trainer::OffPolicy(r) => r.train_until(iterations, deadline)?,
        })
    }

    /// Writes the run's checkpoint to `path` (atomically), as the learner does every
    /// `learn.save_every` iterations.
    pub fn save_checkpoint(&self, path: &Path) -> anyhow::Result<()> {
        match self {
            Trainer::Ppo(r) => r.save_checkpoint(path)?,
            Trainer::OffPolicy(r) => r.save_checkpoint(path)?,
        }
        Ok(())
    }

    /// Iterations completed.
    pub fn iteration(&self) -> usize {
        match self {
            Trainer::Ppo(r) => r.state.iteration,
            Trainer::OffPolicy(r) => r.state.iteration,
        }
    }

    /// The environment.
    pub fn env(&self) -> &TaskVecEnv {
        match self {
            Trainer::Ppo(r) => r.env(),
            Trainer::OffPolicy(r) => r.env(),
        }
    }

    /// The environment, mutably.
    pub fn env_mut(&mut self) -> &mut TaskVecEnv {
        match self {
            Trainer::Ppo(r) => r.env_mut(),
            Trainer::OffPolicy(r) => r.env_mut(),
        }
    }

    /// The current policy, inference only.
    pub fn inference_policy(&self) -> InferencePolicy {
        match self {
            Trainer::Ppo(r) => r.inference_policy(),
            Trainer::OffPolicy(r) => r.inference_policy(),
        }
    }
}
