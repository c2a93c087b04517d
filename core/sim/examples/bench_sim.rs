//! Stand-alone runner of the simulator benchmark (the same code as `physhsi bench sim`):
//! `cargo run --release -p physhsi-sim --example bench_sim -- --envs 1,64 --threads 1,2 --json`.

use clap::Parser;

/// Simulator benchmark.
#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: physhsi_sim::bench::BenchArgs,
}

fn main() -> Result<(), physhsi_sim::SimError> {
    let cli = Cli::parse();
    let report = physhsi_sim::bench::run(&cli.args)?;
    if cli.args.json {
        println!("{}", report.to_json());
    } else {
        print!("{}", report.table());
    }
    Ok(())
}
