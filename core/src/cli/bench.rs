//! `physhsi bench …`: each crate owns its benchmark; this only dispatches and prints.

use clap::Subcommand;
use physhsi_files::say;

/// What to benchmark.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Physics and control steps/s of the G1 scenes for env and thread counts.
    Sim(physhsi_sim::bench::BenchArgs),
    /// PPO and discriminator update throughput and actor latency.
    Learn(physhsi_learn::bench::BenchArgs),
    /// AMP reference-window sampling throughput.
    Motion(physhsi_motion::bench::BenchArgs),
    /// AprilTag detection + estimator update per frame, against the C library.
    Perception(physhsi_sensors::bench::BenchArgs),
    /// The real training loop of a task: env steps/s and where the time goes.
    Train(crate::run::bench::TrainBenchArgs),
}

fn print_json<T: serde::Serialize>(report: &T, pretty: bool) -> anyhow::Result<()> {
    let text = if pretty { serde_json::to_string_pretty(report)? } else { serde_json::to_string(report)? };
    say!("{text}");
    Ok(())
}

/// Runs one benchmark and prints its report (one JSON document with `--json`).
pub fn run(command: BenchCommand) -> anyhow::Result<()> {
    match command {
        BenchCommand::Sim(args) => {
            let report = physhsi_sim::bench::run(&args)?;
            print_json(&report, !args.json)
        }
        BenchCommand::Learn(args) => {
            let report = physhsi_learn::bench::run(&args)?;
            if args.json {
                print_json(&report, false)
            } else {
                say!("{report}");
                Ok(())
            }
        }
        BenchCommand::Motion(args) => {
            let report = physhsi_motion::bench::run(&args)?;
            print_json(&report, !args.json)
        }
        BenchCommand::Train(args) => {
            let report = crate::run::bench::run(&args)?;
            if args.json {
                print_json(&report, false)
            } else {
                say!("{report}");
                Ok(())
            }
        }
        BenchCommand::Perception(args) => {
            let report = physhsi_sensors::bench::run(&args)?;
            if args.json {
                print_json(&report, false)
            } else {
                say!("{report}");
                Ok(())
            }
        }
    }
}
