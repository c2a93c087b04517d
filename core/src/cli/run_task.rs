//! `physhsi run <task> --mode …` and `physhsi config <task>`.

use crate::run::deploy::{DeployPlan, PolicySource, RobotChoice, deploy};
use crate::run::eval::{EvalPlan, evaluate};
use crate::run::train::{POLICY_FILE, RecordPlan, TrainPlan, latest_checkpoint, train};
use crate::run::{ConfigLayers, RunSettings};
use crate::task::{SceneSet, find_task};
use clap::{Args, ValueEnum};
use physhsi_assets::Assets;
use physhsi_files::say;
use physhsi_robot::DdsConfig;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// What to do with the task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    /// Train a policy with AMP + PPO.
    Train,
    /// Evaluate a checkpoint with the paper's success protocol.
    Eval,
    /// Run a checkpoint on the robot interface at 50 Hz.
    Deploy,
}

/// The robot `--mode deploy` drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DeployRobot {
    /// A robot over DDS (a G1, or `physhsi robot sim`).
    Dds,
    /// The simulated robot served over DDS by this process.
    Rehearsal,
    /// The simulated robot in process, without DDS.
    LockStep,
}

/// Where evaluation episodes start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Starts {
    /// The default pose at rest: the paper's protocol.
    Default,
    /// Reference states of the task's clips (a diagnostic, not the paper's protocol).
    Reference,
}

impl Starts {
    /// The name written into eval reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Starts::Default => "default",
            Starts::Reference => "reference",
        }
    }
}

/// Settings shared by every command that builds a task's configuration.
#[derive(Debug, Clone, Args)]
pub struct ConfigSource {
    /// The registered task name (see `physhsi list`).
    pub task: String,
    /// Profile, config file and overrides.
    #[command(flatten)]
    pub layers: ConfigLayers,
}

/// `physhsi config <task>`.
#[derive(Debug, Clone, Args)]
pub struct ConfigArgs {
    /// Task and overrides.
    #[command(flatten)]
    pub source: ConfigSource,
}

/// `physhsi run <task> --mode …`.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Task and overrides.
    #[command(flatten)]
    pub source: ConfigSource,
    /// Train, evaluate or deploy.
    #[arg(long, value_enum)]
    pub mode: Mode,
    /// Number of parallel environments (`env.num_envs`).
    #[arg(long)]
    pub envs: Option<usize>,
    /// Training iterations (`learn.iterations`).
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Run seed (`learn.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder (default `runs/<task>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Resume training from the newest checkpoint in the output folder.
    #[arg(long)]
    pub resume: bool,
    /// Training: a fresh run whose actor, critic, discriminator and normalizers start from this
    /// PPO checkpoint (same observations and network shapes; reward terms may differ, which
    /// `--resume` refuses).
    #[arg(long, value_name = "CHECKPOINT", conflicts_with = "resume")]
    pub warm_start: Option<PathBuf>,
    /// Training: stop after the first iteration that ends past this many minutes of wall clock,
    /// with a checkpoint (each `--resume` starts a fresh budget).
    #[arg(long, value_name = "MINUTES", value_parser = parse_minutes)]
    pub time_limit: Option<std::time::Duration>,
    /// Policy to evaluate or deploy: a policy file or a training checkpoint (default: the
    /// newest checkpoint in the output folder, else the shipped `models/<task>/policy.bin`).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Evaluation: episodes per seed (default 200; the paper's protocol uses 1000). Deploy:
    /// episodes to run (default 1).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Evaluation: number of seeds.
    #[arg(long, default_value_t = 5)]
    pub seeds: usize,
    /// Evaluation: scene distribution.
    #[arg(long, value_enum, default_value_t = SceneSet::Full)]
    pub scenes: SceneSet,
    /// Evaluation: where episodes start.
    #[arg(long, value_enum, default_value_t = Starts::Default)]
    pub starts: Starts,
    /// Record the first environments to this MCAP file (Foxglove: frame transforms and scene
    /// primitives at 50 Hz, plus the per-step reward audit on `/audit/step`). Eval always
    /// records, by default to `<eval folder>/episodes.mcap`.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Deploy: the robot — `dds` (a G1, or `physhsi robot sim` in another process),
    /// `rehearsal` (the simulated robot served over DDS by this process) or `lock-step` (the
    /// simulated robot in process, no DDS, faster than real time).
    #[arg(long, value_enum, default_value_t = DeployRobot::Dds)]
    pub robot: DeployRobot,
    /// Deploy: the network interface DDS uses (`eth0` on the G1's wired network; `lo` for a
    /// rehearsal; default: every interface, or `lo` with `--robot rehearsal`).
    #[arg(long)]
    pub interface: Option<String>,
    /// Deploy: the DDS domain (the Unitree SDK uses 0).
    #[arg(long, default_value_t = 0)]
    pub domain: i32,
    /// Deploy: run an ONNX policy trained elsewhere instead of ours, described by this map
    /// file (model, input and action layout; `docs/deploy.md`); needs the `onnx-engine` build.
    #[arg(long, value_name = "MAP.toml", conflicts_with = "checkpoint")]
    pub onnx_policy: Option<PathBuf>,
    /// Number of environments recorded (default: 1 in training, 4 in evaluation).
    #[arg(long)]
    pub record_envs: Option<usize>,
    /// Control steps recorded from the start, 50 per second (default: 500 in training, 750 =
    /// one full 15 s episode in evaluation).
    #[arg(long)]
    pub record_steps: Option<u64>,
}

fn settings(
    source: &ConfigSource,
    extra: Vec<String>,
) -> anyhow::Result<(Box<dyn crate::task::Task>, RunSettings)> {
    let registration = find_task(&source.task)?;
    let task = (registration.make)();
    let settings = source.layers.settings(&*task, &extra)?;
    Ok((task, settings))
}

/// Prints the effective configuration of a task.
pub fn print_config(args: ConfigArgs) -> anyhow::Result<()> {
    let (_, settings) = settings(&args.source, Vec::new())?;
    say!("{}", settings.to_toml().trim_end());
    Ok(())
}

/// Runs a task in the requested mode.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let mut extra = Vec::new();
    if let Some(n) = args.envs {
        extra.push(format!("env.num_envs={n}"));
    }
    if let Some(seed) = args.seed {
        extra.push(format!("learn.seed={seed}"));
    }
    if matches!(args.mode, Mode::Eval | Mode::Deploy) {
        let registration = find_task(&args.source.task)?;
        let task = (registration.make)();
        extra.extend(task.evaluation_overrides(args.scenes));
        if args.starts == Starts::Reference {
            extra.extend(task.reference_start_overrides().ok_or_else(|| {
                anyhow::anyhow!("--starts reference: task {} has no reference-state starts", args.source.task)
            })?);
        }
    }
    let (task, settings) = settings(&args.source, extra)?;
    let assets = Assets::locate()?;
    let out_dir = args.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&args.source.task));
    match args.mode {
        Mode::Train => {
            let resume = if args.resume {
                let ck = latest_checkpoint(&out_dir).ok_or_else(|| {
                    anyhow::anyhow!("--resume: no model_<iteration>.ckpt in {}", out_dir.display())
                })?;
                Some(ck)
            } else {
                None
            };
            let record = args.record.clone().map(|path| RecordPlan {
                path,
                envs: args.record_envs.unwrap_or(1),
                steps: args.record_steps.unwrap_or(500),
            });
            let plan = TrainPlan {
                out_dir,
                iterations: args.iterations,
                resume,
                warm_start: args.warm_start.clone(),
                time_limit: args.time_limit,
                record,
            };
            train(&*task, settings, &assets, &plan)
        }
        Mode::Eval => {
            let checkpoint = match args.checkpoint.clone() {
                Some(c) => c,
                None => match latest_checkpoint(&out_dir).or_else(|| shipped_policy(&args.source.task)) {
                    Some(c) => c,
                    None => anyhow::bail!(
                        "--mode eval needs --checkpoint: no model_<iteration>.ckpt in {} and no shipped models/{}/{POLICY_FILE}",
                        out_dir.display(),
                        args.source.task
                    ),
                },
            };
            tracing::info!(policy = %checkpoint.display(), "evaluating");
            let starts = match args.starts {
                Starts::Default => "",
                Starts::Reference => "_reference_starts",
            };
            let eval_dir = out_dir.join(format!("eval_{}{starts}", args.scenes.as_str()));
            let record = RecordPlan {
                path: args.record.clone().unwrap_or_else(|| eval_dir.join("episodes.mcap")),
                envs: args.record_envs.unwrap_or(4),
                steps: args.record_steps.unwrap_or(750),
            };
            let plan = EvalPlan {
                checkpoint,
                episodes: args.episodes.unwrap_or(200),
                seeds: args.seeds,
                scenes: args.scenes.as_str().to_string(),
                starts: args.starts.as_str().to_string(),
                out_dir: eval_dir,
                record: Some(record),
            };
            let report = evaluate(&*task, &args.source.task, settings, &assets, &plan)?;
            say!("{}", serde_json::to_string_pretty(&report)?);
            Ok(())
        }
        Mode::Deploy => {
            let policy = match (&args.onnx_policy, args.checkpoint.clone()) {
                (Some(map), _) => PolicySource::Onnx(map.clone()),
                (None, Some(c)) => PolicySource::Native(c),
                (None, None) => PolicySource::Native(shipped_policy(&args.source.task).ok_or_else(|| {
                    anyhow::anyhow!(
                        "--mode deploy needs --checkpoint: there is no shipped models/{}/{POLICY_FILE}",
                        args.source.task
                    )
                })?),
            };
            let dds = |default: Option<&str>| DdsConfig {
                domain_id: args.domain,
                interface: args.interface.clone().or(default.map(str::to_string)),
            };
            let robot = match args.robot {
                DeployRobot::Dds => RobotChoice::Dds(dds(None)),
                DeployRobot::Rehearsal => RobotChoice::Rehearsal(dds(Some("lo"))),
                DeployRobot::LockStep => RobotChoice::LockStep,
            };
            let plan = DeployPlan {
                policy,
                robot,
                episodes: args.episodes.unwrap_or(1),
                out_dir: out_dir.join("deploy"),
            };
            let stop = operator_stop()?;
            let report = deploy(&*task, &args.source.task, &settings, &assets, &plan, &stop)?;
            say!("{}", serde_json::to_string_pretty(&report)?);
            Ok(())
        }
    }
}

/// The operator's stop: Ctrl-C sets it.
fn operator_stop() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        tracing::warn!("operator stop (Ctrl-C): damping");
        flag.store(true, Ordering::Release);
    })
    .map_err(|e| anyhow::anyhow!("installing the Ctrl-C handler: {e}"))?;
    Ok(stop)
}

/// The policy shipped in the repository for `task` (`models/<task>/policy.bin`), looked up from
/// the working directory and from this workspace's root.
pub fn shipped_policy(task: &str) -> Option<PathBuf> {
    let rel = PathBuf::from("models").join(task).join(POLICY_FILE);
    let in_workspace = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join(&rel);
    [rel, in_workspace].into_iter().find(|p| p.is_file())
}

/// `--time-limit`: a positive, finite number of minutes.
fn parse_minutes(text: &str) -> Result<std::time::Duration, String> {
    match text.parse::<f64>() {
        Ok(m) if m.is_finite() && m > 0.0 => Ok(std::time::Duration::from_secs_f64(m * 60.0)),
        _ => Err(format!("`{text}`: expected a positive number of minutes, e.g. 120")),
    }
}
