//! `physhsi bench train`: the real training loop (the code `run --mode train` runs, without
//! an output folder) for a fixed number of iterations, reported as env steps/s and the share
//! of wall time each phase took — the number every throughput change is judged by.

use super::{ConfigLayers, Trainer, build_task};
use crate::task::find_task;
use physhsi_assets::Assets;
use physhsi_learn::config::Algorithm;
use physhsi_learn::logger::TimeSplit;
use serde::Serialize;

/// Arguments of `physhsi bench train`.
#[derive(Debug, Clone, clap::Args)]
pub struct TrainBenchArgs {
    /// The registered task.
    #[arg(long)]
    pub task: String,
    /// Learner (default: the config's `learn.algorithm`).
    #[arg(long, value_enum)]
    pub algorithm: Option<AlgorithmArg>,
    /// Profile, config file and overrides.
    #[command(flatten)]
    pub layers: ConfigLayers,
    /// Parallel environments (`env.num_envs`).
    #[arg(long)]
    pub envs: Option<usize>,
    /// Env worker threads (`env.threads`; 0 = one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Iterations timed (after `--warmup` untimed ones).
    #[arg(long, default_value_t = 3)]
    pub iterations: usize,
    /// Untimed iterations first (allocations, caches, the off-policy buffer's first fill).
    #[arg(long, default_value_t = 1)]
    pub warmup: usize,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
}

/// The learner, as a command-line value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AlgorithmArg {
    /// PPO + AMP.
    Ppo,
    /// Off-policy AMP.
    OffPolicy,
}

/// What `bench train` reports.
#[derive(Debug, Clone, Serialize)]
pub struct TrainBenchReport {
    /// Task.
    pub task: String,
    /// Learner.
    pub algorithm: String,
    /// Parallel environments.
    pub envs: usize,
    /// Env worker threads (resolved).
    pub threads: usize,
    /// Timed iterations.
    pub iterations: usize,
    /// Env steps per second of wall time over the timed iterations.
    pub env_steps_per_s: f64,
    /// Shares of the timed wall time.
    pub split: TimeSplit,
}

impl std::fmt::Display for TrainBenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.split;
        write!(
            f,
            "{} / {}: {} envs, {} threads, {} iterations: {:.0} env steps/s\n  sim {:.1} %, observe+reward {:.1} %, learner {:.1} %, discriminator {:.1} %, other {:.1} %",
            self.task,
            self.algorithm,
            self.envs,
            self.threads,
            self.iterations,
            self.env_steps_per_s,
            100.0 * s.sim,
            100.0 * s.observe_reward,
            100.0 * s.learner,
            100.0 * s.discriminator,
            100.0 * s.other
        )
    }
}

/// Runs the benchmark.
pub fn run(args: &TrainBenchArgs) -> anyhow::Result<TrainBenchReport> {
    anyhow::ensure!(args.iterations > 0, "--iterations must be at least 1");
    let registration = find_task(&args.task)?;
    let task = (registration.make)();
    let mut extra = Vec::new();
    if let Some(n) = args.envs {
        extra.push(format!("env.num_envs={n}"));
    }
    if let Some(t) = args.threads {
        extra.push(format!("env.threads={t}"));
    }
    if let Some(a) = args.algorithm {
        let name = match a {
            AlgorithmArg::Ppo => "ppo",
            AlgorithmArg::OffPolicy => "off_policy",
        };
        extra.push(format!("learn.algorithm=\"{name}\""));
    }
    let mut settings = args.layers.settings(&*task, &extra)?;
    let assets = Assets::locate()?;
    let built = build_task(&*task, &mut settings, &assets)?;
    let algorithm = match settings.learn.algorithm {
        Algorithm::Ppo => "ppo",
        Algorithm::OffPolicy => "off_policy",
    };
    let envs = settings.env.num_envs;
    let threads = match settings.env.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    };
    let mut trainer = Trainer::new(settings.learn.clone(), built.env, built.expert, None)?;
    if args.warmup > 0 {
        trainer.train_until(args.warmup, None)?;
    }
    let logs = trainer.train_until(args.iterations, None)?;
    let (mut steps, mut wall) = (0.0f64, 0.0f64);
    let mut split = TimeSplit::default();
    for l in &logs {
        let w = (envs * settings.learn.steps_per_env) as f64 / l.env_steps_per_s.max(1e-12);
        steps += (envs * settings.learn.steps_per_env) as f64;
        wall += w;
        let t = &l.time_split;
        split.sim += w * t.sim;
        split.observe_reward += w * t.observe_reward;
        split.learner += w * t.learner;
        split.discriminator += w * t.discriminator;
        split.other += w * t.other;
    }
    let k = 1.0 / wall.max(1e-12);
    let split = TimeSplit {
        sim: split.sim * k,
        observe_reward: split.observe_reward * k,
        learner: split.learner * k,
        discriminator: split.discriminator * k,
        other: split.other * k,
    };
    Ok(TrainBenchReport {
        task: args.task.clone(),
        algorithm: algorithm.into(),
        envs,
        threads,
        iterations: logs.len(),
        env_steps_per_s: steps / wall.max(1e-12),
        split,
    })
}
