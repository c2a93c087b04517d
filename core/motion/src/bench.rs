//! `physhsi bench motion`: AMP reference-window sampling throughput on one core (10-frame
//! windows of the release's 61-D chair layout by default), against the goal of 500 k windows/s
//! (the release's 101 376-window expert minibatch in < 0.25 s).

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::features::AmpLayout;
use crate::library::{LibraryOptions, MotionLib};
use crate::skills::SkillConfig;
use crate::windows::{WindowConfig, WindowSampler};

/// The throughput goal of the issue (windows per second).
pub const GOAL_WINDOWS_PER_S: f64 = 500_000.0;

/// Benchmark arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Print the report as JSON (`{"windows_per_s": …, …}`).
    #[arg(long)]
    pub json: bool,
    /// Windows per batch (the release's minibatch for 4096 envs).
    #[arg(long, default_value_t = 101_376)]
    pub batch: usize,
    /// Timed repetitions (best and median are reported).
    #[arg(long, default_value_t = 9)]
    pub reps: usize,
    /// Released task whose skill config and feature layout are used.
    #[arg(long, default_value = "sitdown")]
    pub task: String,
    /// Seed of the sampling stream.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Benchmark result.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BenchReport {
    /// Median throughput over the repetitions.
    pub windows_per_s: f64,
    /// Best throughput.
    pub best_windows_per_s: f64,
    /// Windows per batch.
    pub batch: usize,
    /// Repetitions.
    pub reps: usize,
    /// Features per frame.
    pub dim: usize,
    /// Frames per window.
    pub window: usize,
    /// Clips in the library.
    pub clips: usize,
    /// Median seconds per batch.
    pub seconds_per_batch: f64,
    /// Median throughput / [`GOAL_WINDOWS_PER_S`].
    pub ratio_to_goal: f64,
    /// One-time cost of loading the library and precomputing features (s).
    pub setup_s: f64,
}

/// Runs the benchmark on the current thread.
pub fn run(args: &BenchArgs) -> anyhow::Result<BenchReport> {
    anyhow::ensure!(args.batch > 0 && args.reps > 0, "--batch and --reps must be positive");
    let layout = AmpLayout::release_for_task(&args.task)
        .ok_or_else(|| anyhow::anyhow!("unknown task {:?}", args.task))?;
    let setup = Instant::now();
    let assets = physhsi_assets::Assets::locate()?;
    let cfg = SkillConfig::read(&assets.skill_config(&args.task))?;
    let lib = MotionLib::from_skill_config(&cfg, LibraryOptions::official(&args.task))?;
    let sampler = WindowSampler::new(&lib, WindowConfig::release(layout)).map_err(anyhow::Error::msg)?;
    let setup_s = setup.elapsed().as_secs_f64();
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut out = Vec::new();
    sampler.sample(&mut rng, args.batch, &mut out);
    let mut rates: Vec<f64> = (0..args.reps)
        .map(|_| {
            let t = Instant::now();
            sampler.sample(&mut rng, args.batch, &mut out);
            args.batch as f64 / t.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    let median = rates[rates.len() / 2];
    Ok(BenchReport {
        windows_per_s: median,
        best_windows_per_s: rates[rates.len() - 1],
        batch: args.batch,
        reps: args.reps,
        dim: layout.dim(),
        window: sampler.config().window,
        clips: lib.num_clips(),
        seconds_per_batch: args.batch as f64 / median,
        ratio_to_goal: median / GOAL_WINDOWS_PER_S,
        setup_s,
    })
}

impl BenchReport {
    /// Human-readable text.
    pub fn to_text(&self) -> String {
        format!(
            "motion windows: {:.0} windows/s median ({:.0} best) of {}×{}-D windows, batch {} ({:.3} s), {} clips; {:.2}× the 500k goal; setup {:.2} s",
            self.windows_per_s,
            self.best_windows_per_s,
            self.window,
            self.dim,
            self.batch,
            self.seconds_per_batch,
            self.clips,
            self.ratio_to_goal,
            self.setup_s
        )
    }
}
