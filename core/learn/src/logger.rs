//! Per-iteration training log: one record per iteration written as a CSV row and a JSONL line
//! (flushed every iteration), and a progress bar when stderr is a terminal.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::LearnError;

/// Everything logged for one iteration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IterationLog {
    /// Iteration index (0-based, the one just finished).
    pub iteration: usize,
    /// Env steps taken so far (summed over envs).
    pub env_steps: u64,
    /// Env steps per second in this iteration (rollout + update wall time).
    pub env_steps_per_s: f64,
    /// Where the iteration's wall time went.
    pub time_split: TimeSplit,
    /// Style weight (w_S or c) used in this iteration.
    pub style_weight: f64,
    /// Mean total per-step reward.
    pub reward_total: f64,
    /// Mean env-channel reward r_E.
    pub reward_env: f64,
    /// Mean style reward r_S (unweighted).
    pub reward_style: f64,
    /// Mean return of the episodes that ended in this iteration (NaN if none did).
    pub episode_return: f64,
    /// Mean length of those episodes, in steps.
    pub episode_length: f64,
    /// Episodes that ended in this iteration.
    pub episodes: u64,
    /// Of the episodes that ended in this iteration and began at the default start (not a
    /// reference state), the share whose final state passed the task's success test — the
    /// evaluation protocol's measure; `None` when none ended or the task has no test.
    pub success_rate: Option<f64>,
    /// How many episodes that rate is over.
    pub success_episodes: u64,
    /// Episodes truncated by a physics blow-up in this iteration.
    pub blowups: u64,
    /// Mean unweighted value of every reward term.
    pub reward_terms: BTreeMap<String, f64>,
    /// Mean of every env info scalar (success, failure, …).
    pub info: BTreeMap<String, f64>,
    /// Mean discriminator logit on the rollout's policy windows.
    pub disc_logit_policy: f64,
    /// Mean discriminator logit on reference windows (update minibatches).
    pub disc_logit_expert: f64,
    /// Discriminator accuracy over policy + reference samples (update minibatches).
    pub disc_accuracy: f64,
    /// Discriminator objective.
    pub disc_loss: f64,
    /// Gradient penalty.
    pub grad_penalty: f64,
    /// Policy loss: PPO's clipped surrogate; off-policy, the actor's `−mean Q(s, π(o))`.
    pub policy_loss: f64,
    /// Value loss: PPO's (clipped) value loss; off-policy, the critics' TD loss.
    pub value_loss: f64,
    /// Off-policy: mean Q of the first critic on its batches (NaN for PPO).
    pub q_mean: f64,
    /// Policy entropy (PPO; NaN off-policy).
    pub entropy: f64,
    /// L2C2 policy term.
    pub l2c2_policy: f64,
    /// L2C2 value term.
    pub l2c2_value: f64,
    /// Mean KL between rollout and updated policy (PPO; NaN off-policy).
    pub kl: f64,
    /// Learning rate after the update (off-policy: the actor's).
    pub learning_rate: f64,
    /// Mean action standard deviation (off-policy: the per-env exploration σ, squashed units).
    pub action_std: f64,
    /// Mean gradient norm before clipping (PPO; NaN off-policy).
    pub grad_norm: f64,
    /// Non-finite values received from the env (replaced by 0) in this iteration.
    pub nonfinite_env_values: u64,
    /// Minibatch steps skipped for non-finite losses or gradients.
    pub skipped_steps: u64,
    /// Behaviour-cloning weight of this iteration (`learn.reference_actions`; 0 when off).
    pub reference_action_weight: f64,
    /// Share of the rollout's samples that carried a reference action (0 when off).
    pub reference_action_share: f64,
    /// Mean squared difference between the policy mean and the reference actions over the
    /// labelled samples, per action dimension (NaN when off or none carried one).
    pub reference_action_mse: f64,
}

impl IterationLog {
    /// One rounded line for the console log.
    pub fn summary(&self) -> String {
        let success = self
            .success_rate
            .map_or("–".to_string(), |r| format!("{:.1} % of {}", 100.0 * r, self.success_episodes));
        // No episode ended in this iteration: a dash, not NaN.
        let episodes = |v: f64, digits: usize| {
            if self.episodes == 0 { "–".to_string() } else { format!("{v:.digits$}") }
        };
        format!(
            "iteration {}: {:.2} M env steps, reward {:.4} (style {:.3}), episode return {}, length {}, success {success}, disc accuracy {:.2}, {:.0} steps/s",
            self.iteration,
            self.env_steps as f64 / 1e6,
            self.reward_total,
            self.reward_style,
            episodes(self.episode_return, 2),
            episodes(self.episode_length, 1),
            self.disc_accuracy,
            self.env_steps_per_s
        )
    }

    /// Column names and values in CSV order (fixed fields, then `term/…`, then `info/…`).
    fn columns(&self) -> Vec<(String, String)> {
        let value = serde_json::to_value(self).unwrap_or_default();
        let mut cols = Vec::new();
        if let serde_json::Value::Object(map) = value {
            for (k, v) in map {
                match v {
                    serde_json::Value::Object(inner) => {
                        let prefix = match k.as_str() {
                            "reward_terms" => "term",
                            "time_split" => "time",
                            _ => "info",
                        };
                        for (ik, iv) in inner {
                            cols.push((format!("{prefix}/{ik}"), iv.to_string()));
                        }
                    }
                    serde_json::Value::Null => cols.push((k, String::new())),
                    other => cols.push((k, other.to_string())),
                }
            }
        }
        cols
    }
}

/// Shares of an iteration's wall time (they add up to 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TimeSplit {
    /// Physics: the worlds' substeps (PD law, rapier).
    pub sim: f64,
    /// The rest of the env step: snapshots, observations, reward terms, resets.
    pub observe_reward: f64,
    /// Policy and value inference, returns, the policy/critic update.
    pub learner: f64,
    /// Style rewards and discriminator updates.
    pub discriminator: f64,
    /// Everything else (batch assembly, logging, checks).
    pub other: f64,
}

impl TimeSplit {
    /// Shares from seconds: the env step's wall time (split by the env's own physics share,
    /// `physics_share` of its work), the learner's and the discriminator's, over `wall`.
    pub fn from_seconds(
        wall: f64,
        env_step: f64,
        physics_share: f64,
        learner: f64,
        discriminator: f64,
    ) -> Self {
        let wall = wall.max(1e-12);
        let sim = env_step * physics_share.clamp(0.0, 1.0);
        let other = (wall - env_step - learner - discriminator).max(0.0);
        Self {
            sim: sim / wall,
            observe_reward: (env_step - sim) / wall,
            learner: learner / wall,
            discriminator: discriminator / wall,
            other: other / wall,
        }
    }
}

/// Writes `train.csv` and `train.jsonl` in a run directory.
pub struct IterationLogger {
    csv: BufWriter<File>,
    jsonl: BufWriter<File>,
    csv_path: PathBuf,
    header: Option<Vec<String>>,
    bar: Option<indicatif::ProgressBar>,
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

impl IterationLogger {
    /// Opens (appending) the log files in `dir` and a progress bar over `total` iterations.
    pub fn open(dir: &Path, first: usize, total: usize) -> Result<Self, LearnError> {
        std::fs::create_dir_all(dir).map_err(|e| LearnError::io(dir, e))?;
        let open = |name: &str| {
            let p = dir.join(name);
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&p)
                .map(BufWriter::new)
                .map_err(|e| LearnError::io(p, e))
        };
        let csv_path = dir.join("train.csv");
        let has_header = std::fs::metadata(&csv_path).map(|m| m.len() > 0).unwrap_or(false);
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            b.set_position(first as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} it {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Ok(Self {
            csv: open("train.csv")?,
            jsonl: open("train.jsonl")?,
            csv_path,
            header: has_header.then(Vec::new),
            bar,
        })
    }

    /// Appends one iteration.
    pub fn write(&mut self, log: &IterationLog) -> Result<(), LearnError> {
        let cols = log.columns();
        let io = |e| LearnError::io(&self.csv_path, e);
        match &self.header {
            None => {
                let names: Vec<String> = cols.iter().map(|c| c.0.clone()).collect();
                writeln!(self.csv, "{}", names.iter().map(|n| csv_field(n)).collect::<Vec<_>>().join(","))
                    .map_err(io)?;
                self.header = Some(names);
            }
            Some(h) if !h.is_empty() && h.len() != cols.len() => {
                tracing::warn!("train.csv columns changed; appending rows with the new column set");
            }
            Some(_) => {}
        }
        let io = |e| LearnError::io(&self.csv_path, e);
        writeln!(self.csv, "{}", cols.iter().map(|c| csv_field(&c.1)).collect::<Vec<_>>().join(","))
            .map_err(io)?;
        self.csv.flush().map_err(io)?;
        let line = serde_json::to_string(log).unwrap_or_default();
        writeln!(self.jsonl, "{line}").map_err(io)?;
        self.jsonl.flush().map_err(io)?;
        if let Some(b) = &self.bar {
            b.set_position(log.iteration as u64 + 1);
            let success = log.success_rate.map_or("–".to_string(), |r| format!("{:.0} %", 100.0 * r));
            b.set_message(format!(
                "reward {:.3} style {:.3} success {success} {:.0} steps/s",
                log.reward_total, log.reward_style, log.env_steps_per_s
            ));
        }
        Ok(())
    }

    /// Closes the progress bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}
