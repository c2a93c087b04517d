//! Runs the motion benchmark without the main binary:
//! `cargo run --release -p physhsi-motion --example bench_motion -- [--json] [--batch N]`.

use clap::Parser;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: physhsi_motion::bench::BenchArgs,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let report = physhsi_motion::bench::run(&cli.args)?;
    if cli.args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!("{}", report.to_text());
    }
    Ok(())
}
