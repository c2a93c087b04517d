//! The `physhsi` command line, as a library: parsing, dispatch and exit codes.
//!
//! Exit status: 0 on success, 1 when a command fails, 2 for usage errors (including an unknown
//! task name, whose message lists the registered tasks).

mod bench;
mod run_task;

use crate::task::{UnknownTask, registered_tasks};
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// `physhsi`: train, evaluate and deploy natural humanoid–scene interaction skills for the G1.
#[derive(Debug, Parser)]
#[command(name = "physhsi", version, about)]
pub struct Cli {
    /// Log filter (tracing `EnvFilter` syntax), e.g. `info` or `physhsi_core=debug`.
    #[arg(long, global = true, default_value = "info", env = "PHYSHSI_LOG")]
    pub log: String,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The top-level commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the registered tasks with a one-line description each.
    List,
    /// Train, evaluate or deploy a task.
    Run(run_task::RunArgs),
    /// Print a task's effective configuration (profile defaults, file and --set overrides).
    Config(run_task::ConfigArgs),
    /// Benchmarks (simulation, learning, motion sampling, perception, recording).
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Motion data: import the released dataset, export, annotate, split, smooth, inspect,
    /// replay, check.
    #[command(subcommand)]
    Data(crate::data::DataCli),
    /// Draw a training run's learning curves (`<run-dir>/train.jsonl`) into a PNG.
    Curves(CurvesArgs),
    /// Perception: the localization study and the offline replay of robot logs.
    #[command(subcommand)]
    Perception(physhsi_sensors::cli::PerceptionCommand),
    /// Check a shared-data folder (default: `$PHYSHSI_ASSETS`, else `../shared`) and name what
    /// is missing; exits 1 when anything is.
    Assets(AssetsArgs),
}

/// Arguments of `physhsi assets`.
#[derive(Debug, clap::Args)]
pub struct AssetsArgs {
    /// The folder to check (holds `assets/g1` and `data/physhsi`).
    #[arg(long)]
    pub dir: Option<std::path::PathBuf>,
}

/// Arguments of `physhsi curves`.
#[derive(Debug, clap::Args)]
pub struct CurvesArgs {
    /// A training output folder (holds `train.jsonl`).
    pub run_dir: std::path::PathBuf,
    /// Output PNG (default `<run-dir>/learning_curves.png`).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
}

/// Parses the process arguments, runs the command and returns the exit status.
pub fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => {
            let _ = err.print();
            return if err.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    init_logging(&cli.log);
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            if err.downcast_ref::<UnknownTask>().is_some() { ExitCode::from(2) } else { ExitCode::from(1) }
        }
    }
}

fn init_logging(filter: &str) {
    let filter = tracing_subscriber::EnvFilter::try_new(filter)
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    use std::io::IsTerminal;
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .try_init();
}

fn execute(command: Command) -> anyhow::Result<()> {
    match command {
        Command::List => {
            list_tasks();
            Ok(())
        }
        Command::Run(args) => run_task::run(args),
        Command::Config(args) => run_task::print_config(args),
        Command::Bench(b) => bench::run(b),
        Command::Data(d) => d.run(),
        Command::Perception(p) => p.run(),
        Command::Assets(a) => check_assets(a),
        Command::Curves(c) => {
            let out = c.out.unwrap_or_else(|| c.run_dir.join("learning_curves.png"));
            crate::run::curves::plot_run(&c.run_dir, &out)?;
            println!("{}", out.display());
            Ok(())
        }
    }
}

fn check_assets(args: AssetsArgs) -> anyhow::Result<()> {
    let assets = match args.dir {
        Some(d) => physhsi_assets::Assets::at(d),
        None => physhsi_assets::Assets::locate()?,
    };
    let report = assets.check();
    let missing: Vec<_> = report.iter().filter(|e| !e.present).collect();
    println!(
        "{}: {} of {} expected files and folders present",
        assets.root().display(),
        report.len() - missing.len(),
        report.len()
    );
    for m in &missing {
        println!("missing: {} ({})", m.path.display(), m.what);
    }
    anyhow::ensure!(
        missing.is_empty(),
        "{} missing; see the README section \"Shared data\" for where each piece comes from",
        missing.len()
    );
    Ok(())
}

fn list_tasks() {
    let tasks = registered_tasks();
    if tasks.is_empty() {
        println!("no tasks are registered (a binary must name each task crate it links)");
    }
    let width = tasks.iter().map(|t| t.name.len()).max().unwrap_or(0);
    for t in tasks {
        println!("{:width$}  {}", t.name, t.description);
    }
}
