//! The `physhsi` command line, as a library: parsing, dispatch and exit codes.
//!
//! Exit status: 0 on success, 1 when a command fails, 2 for usage errors (including an unknown
//! task name, whose message lists the registered tasks).

mod bench;
mod export;
mod robot;
mod run_task;

use physhsi_files::say;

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
    Run(Box<run_task::RunArgs>),
    /// Print a task's effective configuration (profile defaults, file and --set overrides).
    Config(run_task::ConfigArgs),
    /// Benchmarks (simulation, learning, motion sampling, perception, recording).
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Motion data: import the released dataset, export, annotate, split, smooth, inspect,
    /// replay, check.
    #[command(subcommand)]
    Data(crate::data::DataCli),
    /// Draw a training run's learning curves (`<run-dir>/train.jsonl`) into a PNG and print its
    /// milestones (env steps and minutes to first success and to 10 / 25 / 50 % success).
    Curves(CurvesArgs),
    /// Perception: the localization study and the offline replay of robot logs.
    #[command(subcommand)]
    Perception(physhsi_sensors::cli::PerceptionCommand),
    /// Check a shared-data folder (default: `$PHYSHSI_ASSETS`, else `../shared`) and name what
    /// is missing; exits 1 when anything is.
    Assets(AssetsArgs),
    /// Trained policies: export the inference-only part of a checkpoint, describe a policy.
    #[command(subcommand)]
    Policy(PolicyCommand),
    /// The simulated robot for deploy rehearsals.
    #[command(subcommand)]
    Robot(robot::RobotCommand),
    /// Export a trained policy for other runtimes: ONNX, with the normalizer and action head
    /// folded in and the robot's joint order, gains, default pose and observation layout as
    /// metadata.
    Export(export::ExportArgs),
}

/// `physhsi policy …`.
#[derive(Debug, Subcommand)]
pub enum PolicyCommand {
    /// Write the inference-only policy (actor, observation normalizer, action mapping, the
    /// run's config) of a policy file or either learner's checkpoint.
    Export {
        /// Policy file or training checkpoint.
        input: std::path::PathBuf,
        /// Output policy file.
        #[arg(long)]
        out: std::path::PathBuf,
    },
    /// Print what a policy file or checkpoint holds: layout, size, training extent.
    Info {
        /// Policy file or training checkpoint.
        input: std::path::PathBuf,
    },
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
    /// Default-start episodes a success rate is measured over for the milestones table.
    #[arg(long, default_value_t = 200)]
    pub window: u64,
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
        Err(err) if is_closed_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            if err.downcast_ref::<UnknownTask>().is_some() { ExitCode::from(2) } else { ExitCode::from(1) }
        }
    }
}

/// Whether `err` is stdout's reader having gone away (see [`physhsi_files::stdout`]).
fn is_closed_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

fn init_logging(filter: &str) {
    // dust_dds reports every received sample at info level.
    let filter = format!("{filter},dust_dds=warn");
    let filter = tracing_subscriber::EnvFilter::try_new(&filter)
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
        Command::List => list_tasks(),
        Command::Run(args) => run_task::run(*args),
        Command::Config(args) => run_task::print_config(args),
        Command::Bench(b) => bench::run(b),
        Command::Robot(r) => robot::run(r),
        Command::Data(d) => d.run(),
        Command::Perception(p) => p.run(),
        Command::Assets(a) => check_assets(a),
        Command::Policy(p) => policy_command(p),
        Command::Export(e) => export::run(e),
        Command::Curves(c) => {
            let out = c.out.unwrap_or_else(|| c.run_dir.join("learning_curves.png"));
            crate::run::curves::plot_run(&c.run_dir, &out)?;
            say!("{}", out.display());
            let rows = crate::run::curves::read_log(&c.run_dir.join("train.jsonl"))?;
            let report =
                crate::run::milestones::milestones(&rows, &crate::run::milestones::DEFAULT_RATES, c.window)?;
            say!("{}", report.markdown(c.window));
            Ok(())
        }
    }
}

fn policy_command(command: PolicyCommand) -> anyhow::Result<()> {
    use physhsi_learn::inference::{ActionHead, InferencePolicy};
    match command {
        PolicyCommand::Export { input, out } => {
            let policy = InferencePolicy::load(&input)?;
            policy.save(&out)?;
            say!(
                "{}: iteration {}, {} env steps, actor {} KiB",
                out.display(),
                policy.iteration,
                policy.env_steps,
                policy.parameter_bytes() / 1024
            );
        }
        PolicyCommand::Info { input } => {
            let p = InferencePolicy::load(&input)?;
            let spec = p.actor.spec();
            let head = match p.head {
                ActionHead::Linear => "linear (the Gaussian mean)",
                ActionHead::Squashed { .. } => "squashed onto the action bounds",
            };
            say!("{}", input.display());
            say!("  trained: {} iterations, {} env steps", p.iteration, p.env_steps);
            say!(
                "  actor: {} → {:?} → {} ({:?}), {} parameters ({} KiB), output {head}",
                spec.input,
                spec.hidden,
                spec.output,
                spec.activation,
                p.actor.num_params(),
                p.parameter_bytes() / 1024
            );
            say!("  observation normalizer: {}", if p.normalizer.is_some() { "yes" } else { "no" });
            say!("  actor observation ({} values):", p.spec.actor_obs.dim());
            for s in &p.spec.actor_obs.slices {
                say!("    {} [{}]", s.name, s.len);
            }
        }
    }
    Ok(())
}

fn check_assets(args: AssetsArgs) -> anyhow::Result<()> {
    let assets = match args.dir {
        Some(d) => physhsi_assets::Assets::at(d),
        None => physhsi_assets::Assets::locate()?,
    };
    let report = assets.check();
    let missing: Vec<_> = report.iter().filter(|e| !e.present).collect();
    say!(
        "{}: {} of {} expected files and folders present",
        assets.root().display(),
        report.len() - missing.len(),
        report.len()
    );
    for m in &missing {
        say!("missing: {} ({})", m.path.display(), m.what);
    }
    anyhow::ensure!(
        missing.is_empty(),
        "{} missing; see the README section \"Shared data\" for where each piece comes from",
        missing.len()
    );
    Ok(())
}

fn list_tasks() -> anyhow::Result<()> {
    let tasks = registered_tasks();
    if tasks.is_empty() {
        say!("no tasks are registered (a binary must name each task crate it links)");
    }
    let width = tasks.iter().map(|t| t.name.len()).max().unwrap_or(0);
    for t in tasks {
        say!("{:width$}  {}", t.name, t.description);
        for style in (t.make)().styles() {
            say!("{:width$}    --style {}: {}", "", style.name, style.description);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    /// A positional argument that shared the global `--log`'s id made clap panic on every
    /// `perception replay`.
    #[test]
    fn perception_replay_parses_next_to_the_global_log_filter() {
        let cli = Cli::try_parse_from([
            "physhsi",
            "--log",
            "warn",
            "perception",
            "replay",
            "episode.mcap",
            "--object",
            "chair",
        ])
        .unwrap();
        assert_eq!(cli.log, "warn");
        let Command::Perception(physhsi_sensors::cli::PerceptionCommand::Replay(args)) = cli.command else {
            panic!("parsed as {:?}", cli.command)
        };
        assert_eq!(args.log, std::path::PathBuf::from("episode.mcap"));
        assert_eq!(args.object.as_deref(), Some("chair"));
        let e = Cli::try_parse_from(["physhsi", "perception", "replay", "episode.mcap"]).unwrap_err();
        assert!(e.to_string().contains("--object"), "{e}");
    }
}
