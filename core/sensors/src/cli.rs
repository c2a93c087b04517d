//! `physhsi perception …`: the subcommands the `physhsi` binary mounts.

use crate::replay::{self, ReplayArgs};
use crate::study::{self, StudyConfig};
use anyhow::Context;
use physhsi_files::say;
use std::path::PathBuf;

/// The perception subcommands.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum PerceptionCommand {
    /// Reproduce the paper's localization study (§VI-B) in simulation: CSV, PNG, summary.
    Study(StudyArgs),
    /// Run the estimator offline on a recorded MCAP log and write the estimates as MCAP.
    Replay(ReplayArgs),
}

/// Options of `physhsi perception study`.
#[derive(Debug, Clone, clap::Args)]
pub struct StudyArgs {
    /// Number of scripted approaches.
    #[arg(long, default_value_t = 50)]
    pub trials: usize,
    /// Run seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder (created if missing).
    #[arg(long, default_value = "runs/perception-study")]
    pub out: PathBuf,
    /// Use the release's values (49.3° camera mount, ε = 0.65 m) instead of the paper's.
    #[arg(long)]
    pub official: bool,
    /// Edge of the tag's black square (metres).
    #[arg(long)]
    pub tag_size: Option<f32>,
    /// Camera frame rate (Hz).
    #[arg(long)]
    pub camera_hz: Option<f64>,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

impl StudyArgs {
    /// The study configuration these options select.
    pub fn config(&self) -> anyhow::Result<StudyConfig> {
        let base = if self.official { StudyConfig::official() } else { StudyConfig::paper() };
        let config = StudyConfig {
            trials: self.trials,
            seed: self.seed,
            tag_size_m: self.tag_size.unwrap_or(base.tag_size_m),
            camera_hz: self.camera_hz.unwrap_or(base.camera_hz),
            ..base
        };
        if !(config.tag_size_m.is_finite() && config.tag_size_m > 0.0) {
            anyhow::bail!("--tag-size {}: expected a size > 0 m", config.tag_size_m);
        }
        if !(config.camera_hz.is_finite() && config.camera_hz > 0.0) {
            anyhow::bail!("--camera-hz {}: expected a rate > 0 Hz", config.camera_hz);
        }
        Ok(config)
    }
}

impl PerceptionCommand {
    /// Runs the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            Self::Study(args) => run_study(&args),
            Self::Replay(args) => run_replay(&args),
        }
    }
}

fn run_study(args: &StudyArgs) -> anyhow::Result<()> {
    let config = args.config()?;
    tracing::info!(?config, "perception study");
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create the output folder {}", args.out.display()))?;
    let bar = indicatif::ProgressBar::new(config.trials as u64);
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let results = study::run_study(&config, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let summary = study::summarize(&results);
    study::write_csv(&args.out, &results)?;
    study::write_plot(&args.out.join("localization.png"), &results)?;
    let json = serde_json::to_string_pretty(&summary)?;
    physhsi_files::write_atomic(&args.out.join("summary.json"), json.as_bytes())?;
    if args.json {
        say!("{json}");
    } else {
        say!(
            "{} trials: coarse error median {:.3} m (paper ≈ 0.35), fine error median within 2 m \
             {:.3} m (paper ≈ 0.05), switch distance median {:.2} m (paper ≈ 2.4), tag acquired \
             in {:.0} % of trials (paper 15/17 = 88 %); outputs in {}",
            summary.trials,
            summary.coarse_error_m_median,
            summary.fine_error_m_median_within_2m,
            summary.switch_distance_m_median,
            100.0 * summary.acquired_fraction,
            args.out.display()
        );
    }
    Ok(())
}

fn run_replay(args: &ReplayArgs) -> anyhow::Result<()> {
    let out = args.out.clone().unwrap_or_else(|| replay::default_output(&args.log));
    let estimates = replay::replay(args)?;
    let fine = estimates
        .iter()
        .filter(|(_, e)| e.state == physhsi_perception::estimator::EstimateState::Fine)
        .count();
    say!("{}: {} estimates ({fine} fine) written to {}", args.log.display(), estimates.len(), out.display());
    Ok(())
}
