//! `physhsi robot sim <task>`: the simulated G1 served over DDS in real time, for rehearsing
//! `physhsi run <task> --mode deploy` from another process or machine.

use super::run_task::ConfigSource;
use crate::deploy::dds::serve;
use crate::run::deploy::{DeployKit, SimulatorCounters};
use crate::task::{SceneSet, find_task};
use clap::{Args, Subcommand};
use physhsi_assets::Assets;
use physhsi_files::say;
use physhsi_robot::DdsConfig;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// `physhsi robot …`.
#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Serve the simulated robot in the task's evaluation scenes over the G1's DDS topics
    /// (`rt/lowstate` after every 5 ms physics step, `rt/lowcmd` applied as the motor drivers
    /// do, the localization on `rt/physhsi/localization`), grading every episode with the
    /// task's success test.
    Sim(SimArgs),
}

/// Arguments of `physhsi robot sim`.
#[derive(Debug, Clone, Args)]
pub struct SimArgs {
    /// Task and overrides.
    #[command(flatten)]
    pub source: ConfigSource,
    /// The network interface (default `lo`).
    #[arg(long, default_value = "lo")]
    pub interface: String,
    /// The DDS domain.
    #[arg(long, default_value_t = 0)]
    pub domain: i32,
    /// Stop after this many graded episodes.
    #[arg(long, default_value_t = 1)]
    pub episodes: usize,
    /// Scene distribution of the episodes.
    #[arg(long, value_enum, default_value_t = SceneSet::Full)]
    pub scenes: SceneSet,
    /// Seconds to wait for a controller.
    #[arg(long, default_value_t = 60.0)]
    pub wait: f32,
    /// Where to write the graded episodes (JSON).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write each episode's perception inputs to sensor logs in this folder
    /// (`perception_<episode>.mcap`; `physhsi perception replay --object <name>` re-runs them).
    #[arg(long)]
    pub record_perception: Option<PathBuf>,
}

/// Runs a `physhsi robot` command.
pub fn run(cmd: RobotCommand) -> anyhow::Result<()> {
    let RobotCommand::Sim(args) = cmd;
    anyhow::ensure!(args.episodes > 0, "--episodes must be at least 1");
    anyhow::ensure!(args.wait.is_finite() && args.wait > 0.0, "--wait = {}: expected seconds > 0", args.wait);
    let task = (find_task(&args.source.task)?.make)();
    let settings = args.source.layers.settings(&*task, &task.evaluation_overrides(args.scenes))?;
    let assets = Assets::locate()?;
    let kit = DeployKit::new(&*task, &settings, &assets)?;
    let mut sim = kit.sim_robot(settings.learn.seed.wrapping_add(1000))?;
    if let Some(dir) = &args.record_perception {
        sim.record_perception_inputs(dir)?;
    }
    let robot = Arc::new(Mutex::new(sim));
    let cfg = DdsConfig { domain_id: args.domain, interface: Some(args.interface.clone()) };
    tracing::info!(task = %args.source.task, interface = %args.interface, domain = args.domain, "simulated robot waiting for a controller");
    let episodes = args.episodes;
    let stats =
        serve(robot.clone(), &cfg, Duration::from_secs_f32(args.wait), &AtomicBool::new(false), |r| {
            r.results().len() >= episodes && r.stop_acknowledged()
        })?;
    let (results, simulator) = {
        let mut r = robot.lock().map_err(|_| anyhow::anyhow!("the simulated robot's lock is poisoned"))?;
        r.finish_perception_log()?;
        (r.results().to_vec(), SimulatorCounters::of(&r))
    };
    let report = serde_json::json!({
        "task": args.source.task,
        "episodes": results,
        "served": stats,
        "simulator": simulator,
    });
    let text = serde_json::to_string_pretty(&report)?;
    if let Some(path) = &args.report {
        physhsi_files::write_atomic(path, text.as_bytes())?;
    }
    say!("{text}");
    Ok(())
}
