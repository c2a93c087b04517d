//! Runs the learner benchmark outside the CLI:
//! `cargo run --release -p physhsi-learn --example bench_learn -- --threads 1,2 [--json]`.

use clap::Parser;
use physhsi_learn::bench::{BenchArgs, run};

/// Learner benchmark at the paper's sizes.
#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: BenchArgs,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let cli = Cli::parse();
    let report = run(&cli.args)?;
    if cli.args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print!("{report}");
    }
    Ok(())
}
