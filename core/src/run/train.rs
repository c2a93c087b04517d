//! `physhsi run <task> --mode train`: trains with the generic AMP + PPO runner.

use super::{RunSettings, Trainer, build_task};
use crate::task::Task;
use physhsi_assets::Assets;
use std::path::{Path, PathBuf};

/// The inference-only policy a finished (or stopped) training run writes into its folder.
pub const POLICY_FILE: &str = "policy.bin";

/// Where a training run writes and where it starts from.
#[derive(Debug, Clone)]
pub struct TrainPlan {
    /// Output folder (logs, checkpoints, the effective config).
    pub out_dir: PathBuf,
    /// Iterations to run (overrides `learn.iterations` when given).
    pub iterations: Option<usize>,
    /// Resume from this checkpoint.
    pub resume: Option<PathBuf>,
    /// Start a fresh run's networks from this checkpoint ([`Trainer::warm_start`]).
    pub warm_start: Option<PathBuf>,
    /// Stop (with a checkpoint) after the first iteration that ends past this wall-clock budget.
    pub time_limit: Option<std::time::Duration>,
    /// Record the first envs to MCAP.
    pub record: Option<RecordPlan>,
}

/// What `--record` asks for.
#[derive(Debug, Clone)]
pub struct RecordPlan {
    /// Output MCAP file.
    pub path: PathBuf,
    /// Number of envs recorded (the first ones).
    pub envs: usize,
    /// Control steps recorded from the start.
    pub steps: u64,
}

impl RecordPlan {
    /// Opens the MCAP file, writes the run's provenance (command, seed, effective config) and
    /// starts recording `env`'s first envs.
    pub fn start(&self, env: &mut crate::env::TaskVecEnv, settings: &RunSettings) -> anyhow::Result<()> {
        let mut recorder = physhsi_record::Recorder::create(&self.path)?;
        recorder.provenance(&physhsi_record::Provenance {
            tool: "physhsi".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            command: std::env::args().collect::<Vec<_>>().join(" "),
            seed: Some(settings.learn.seed),
            config: settings.to_toml(),
            extra: Default::default(),
        })?;
        env.start_recording(recorder, self.envs, self.steps)
    }
}

/// The newest `model_<iteration>.ckpt` in `dir`, if any.
pub fn latest_checkpoint(dir: &Path) -> Option<PathBuf> {
    let entries = std::fs::read_dir(dir).ok()?;
    entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            let it: usize =
                p.file_name()?.to_str()?.strip_prefix("model_")?.strip_suffix(".ckpt")?.parse().ok()?;
            Some((it, p))
        })
        .max_by_key(|(it, _)| *it)
        .map(|(_, p)| p)
}

/// Trains `task` with `settings`, writing into `plan.out_dir`.
pub fn train(
    task: &dyn Task,
    mut settings: RunSettings,
    assets: &Assets,
    plan: &TrainPlan,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(&plan.out_dir)
        .map_err(|e| anyhow::anyhow!("cannot create output folder {}: {e}", plan.out_dir.display()))?;
    let mut built = build_task(task, &mut settings, assets)?;
    if let Some(r) = &plan.record {
        r.start(&mut built.env, &settings)?;
    }
    physhsi_files::write_atomic(&plan.out_dir.join("config.toml"), settings.to_toml().as_bytes())?;
    let iterations = plan.iterations.unwrap_or(settings.learn.iterations);
    let out = Some(plan.out_dir.clone());
    let mut runner = match (&plan.resume, &plan.warm_start) {
        (Some(_), Some(_)) => anyhow::bail!("--resume and --warm-start exclude each other"),
        (Some(ck), None) => {
            tracing::info!(checkpoint = %ck.display(), "resuming");
            Trainer::resume(ck, Some(settings.learn.clone()), built.env, built.expert, out)?
        }
        (None, Some(ck)) => {
            tracing::info!(checkpoint = %ck.display(), "warm start");
            Trainer::warm_start(ck, settings.learn.clone(), built.env, built.expert, out)?
        }
        (None, None) => Trainer::new(settings.learn.clone(), built.env, built.expert, out)?,
    };
    let done = runner.iteration();
    let remaining = iterations.saturating_sub(done);
    tracing::info!(
        envs = runner.env().worlds().count(),
        done,
        remaining,
        out = %plan.out_dir.display(),
        "training"
    );
    let deadline = plan.time_limit.map(|t| std::time::Instant::now() + t);
    runner.train_until(remaining, deadline)?;
    if let Some(done) = runner.env_mut().finish_recording()? {
        tracing::info!(path = %done.path.display(), messages = done.message_count, "recording written");
    }
    tracing::info!(blowups = runner.env().blowups(), "training finished");
    let policy = runner.inference_policy();
    let policy_path = plan.out_dir.join(POLICY_FILE);
    policy.save(&policy_path)?;
    tracing::info!(
        path = %policy_path.display(),
        kib = policy.parameter_bytes() / 1024,
        "inference policy written"
    );
    let png = plan.out_dir.join("learning_curves.png");
    match super::curves::plot_run(&plan.out_dir, &png) {
        Ok(()) => tracing::info!(path = %png.display(), "learning curves written"),
        Err(e) => tracing::warn!(error = %format!("{e:#}"), "learning curves not written"),
    }
    Ok(())
}
