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
    /// Share of the iteration's wall time spent in `VecEnv::step`.
    pub sim_share: f64,
    /// Share spent in the learner (inference during rollouts, GAE, update).
    pub learn_share: f64,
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
    /// PPO surrogate loss.
    pub surrogate_loss: f64,
    /// Value loss.
    pub value_loss: f64,
    /// Policy entropy.
    pub entropy: f64,
    /// L2C2 policy term.
    pub l2c2_policy: f64,
    /// L2C2 value term.
    pub l2c2_value: f64,
    /// Mean KL between rollout and updated policy.
    pub kl: f64,
    /// Learning rate after the update.
    pub learning_rate: f64,
    /// Mean action standard deviation.
    pub action_std: f64,
    /// Mean gradient norm before clipping.
    pub grad_norm: f64,
    /// Non-finite values received from the env (replaced by 0) in this iteration.
    pub nonfinite_env_values: u64,
    /// Minibatch steps skipped for non-finite losses or gradients.
    pub skipped_steps: u64,
}

impl IterationLog {
    /// Column names and values in CSV order (fixed fields, then `term/…`, then `info/…`).
    fn columns(&self) -> Vec<(String, String)> {
        let value = serde_json::to_value(self).unwrap_or_default();
        let mut cols = Vec::new();
        if let serde_json::Value::Object(map) = value {
            for (k, v) in map {
                match v {
                    serde_json::Value::Object(inner) => {
                        let prefix = if k == "reward_terms" { "term" } else { "info" };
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
            b.set_message(format!(
                "reward {:.4} style {:.3} {:.0} steps/s",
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
