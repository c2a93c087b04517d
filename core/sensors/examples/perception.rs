//! Stand-alone entry point for the perception subcommands and the benchmark, for use before
//! the `physhsi` binary mounts them (`physhsi perception …`, `physhsi bench perception`):
//!
//! ```text
//! cargo run --release -p physhsi-sensors --example perception -- study --json
//! cargo run --release -p physhsi-sensors --example perception -- bench --json
//! ```

use clap::Parser;
use physhsi_sensors::bench::{self, BenchArgs};
use physhsi_sensors::cli::PerceptionCommand;

/// `perception <study|replay|bench>`.
#[derive(Debug, Parser)]
enum Cli {
    /// The perception subcommands.
    #[command(flatten)]
    Perception(PerceptionCommand),
    /// Detection + estimator update per frame, kornia against the AprilTag C library.
    Bench(BenchArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse() {
        Cli::Perception(command) => command.run(),
        Cli::Bench(args) => {
            let report = bench::run(&args)?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!("{report}");
            }
            Ok(())
        }
    }
}
