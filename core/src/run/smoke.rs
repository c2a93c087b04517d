//! The task crates' CI smoke runs (feature `test-support`): a tiny learner that trains a few
//! iterations in seconds, and the evaluation protocol run briefly on what it saved. Each task's
//! `tests/smoke.rs` asserts its own outcomes on the returned log and report.

use super::RunSettings;
use super::eval::{EvalPlan, EvalReport, evaluate};
use super::train::{TrainPlan, latest_checkpoint, train};
use crate::config::parse_set;
use crate::profile::Profile;
use crate::task::{SceneSet, Task};
use physhsi_assets::Assets;
use std::path::Path;

/// Learner settings of a smoke run: 8 envs × 8 steps, 32-wide networks, a checkpoint every 4
/// iterations.
const SMOKE_SETS: [&str; 8] = [
    "env.num_envs=8",
    "learn.steps_per_env=8",
    "learn.ppo.minibatches=2",
    "learn.ppo.epochs=1",
    "learn.networks.actor_hidden=[32, 32]",
    "learn.networks.critic_hidden=[32, 32]",
    "learn.amp.hidden=[32, 32]",
    "learn.save_every=4",
];

/// The paper-profile settings of `task` with the smoke learner and `extra` overrides.
pub fn smoke_settings(task: &dyn Task, extra: &[&str]) -> RunSettings {
    let sets: Vec<_> =
        SMOKE_SETS.iter().chain(extra).map(|s| parse_set(s).expect("a valid override")).collect();
    RunSettings::build(task, Profile::Paper, None, &sets).expect("the smoke settings build")
}

/// Trains `task` for `iterations` with the smoke learner and `extra` overrides into `dir`, and
/// returns the rows of its `train.jsonl`.
pub fn smoke_train(
    task: &dyn Task,
    assets: &Assets,
    dir: &Path,
    iterations: usize,
    extra: &[&str],
) -> anyhow::Result<Vec<serde_json::Value>> {
    let plan = TrainPlan {
        out_dir: dir.to_path_buf(),
        iterations: Some(iterations),
        resume: None,
        warm_start: None,
        time_limit: None,
        record: None,
    };
    train(task, smoke_settings(task, extra), assets, &plan)?;
    let log = std::fs::read_to_string(dir.join("train.jsonl"))?;
    Ok(log.lines().map(serde_json::from_str).collect::<Result<_, _>>()?)
}

/// Evaluates the latest checkpoint in `dir` by the task's protocol on in-distribution scenes,
/// `episodes` episodes of `episode_length_s`, one seed, with `extra` overrides laid after the
/// protocol's.
pub fn smoke_evaluation(
    task: &dyn Task,
    name: &str,
    assets: &Assets,
    dir: &Path,
    (episodes, episode_length_s): (usize, f32),
    extra: &[&str],
) -> anyhow::Result<EvalReport> {
    let checkpoint =
        latest_checkpoint(dir).ok_or_else(|| anyhow::anyhow!("no checkpoint in {}", dir.display()))?;
    let plan = EvalPlan {
        checkpoint,
        episodes,
        seeds: 1,
        scenes: "in_distribution".into(),
        starts: "default".into(),
        out_dir: dir.join("eval"),
        record: None,
    };
    let sets: Vec<String> = task
        .evaluation_overrides(SceneSet::InDistribution)
        .into_iter()
        .chain([format!("task.episode_length_s={episode_length_s}")])
        .chain(extra.iter().map(|s| s.to_string()))
        .collect();
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    evaluate(task, name, smoke_settings(task, &sets), assets, &plan)
}
