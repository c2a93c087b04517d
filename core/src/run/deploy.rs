//! From settings to a deploy runtime and a simulated robot (the task's observation, masks,
//! gains and default pose, checked against the policy's layout), and the deploy run itself:
//! episodes on a robot over DDS, a rehearsal against the simulated robot over DDS, or a
//! lock-step run in process.

use super::RunSettings;
use crate::deploy::clock::{Clock, MonotonicClock, SteppedClock};
use crate::deploy::dds::{self, DdsLink, ServeStats};
use crate::deploy::input::DeployInput;
use crate::deploy::record::McapDeployLog;
use crate::deploy::robot::RobotLink;
use crate::deploy::runtime::{ActionMapping, Actor, DeployEpisode, DeployRuntime};
use crate::deploy::safety::SafetyLimits;
use crate::deploy::sim_robot::{LockStepLink, RehearsalEpisode, SimRobot};
use crate::deploy::timing::{TickStats, TickTimer};
use crate::task::{NUM_JOINTS, ObsSchema, Observation, Task, TaskBuild};
use physhsi_assets::Assets;
use physhsi_learn::inference::InferencePolicy;
use physhsi_robot::DdsConfig;
use physhsi_sim::{G1Model, World};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A task built once for deployment: what the runtime and the simulated robot need from it.
pub struct DeployKit {
    build: TaskBuild,
    observation: Option<Box<dyn Observation>>,
    model: Arc<G1Model>,
    settings: RunSettings,
    mapping: ActionMapping,
    dt: f32,
}

impl DeployKit {
    /// Loads the robot and builds `task` with `settings`.
    pub fn new(task: &dyn Task, settings: &RunSettings, assets: &Assets) -> anyhow::Result<Self> {
        settings.deploy.validate()?;
        let (model, mut build) = super::build::model_and_task(task, settings, assets)?;
        let observation =
            Some(std::mem::replace(&mut build.task_observation, Box::new(crate::task::NoTaskObservation)));
        let mapping = ActionMapping {
            kp: model.kp(),
            kd: model.kd(),
            q_default: model.default_pose(build.default_pose),
            action_scale: settings.sim.action_scale,
        };
        let dt = settings.sim.dt * settings.sim.decimation as f32;
        let rate = 1.0 / dt;
        anyhow::ensure!(
            (rate - settings.deploy.control_hz).abs() < 1e-3,
            "deploy.control_hz = {} but the policy steps at {rate} Hz (sim.dt · sim.decimation = {dt} s): expected {rate}",
            settings.deploy.control_hz
        );
        Ok(Self { build, observation, model, settings: settings.clone(), mapping, dt })
    }

    /// How actions become PD targets.
    pub fn mapping(&self) -> &ActionMapping {
        &self.mapping
    }

    /// The robot's joints in our (the policy's) order, by URDF name.
    pub fn joint_names(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// The policy step rate (Hz).
    pub fn control_hz(&self) -> f32 {
        1.0 / self.dt
    }

    /// The safety limits: `[deploy.safety]` and the URDF's joint limits.
    pub fn limits(&self) -> SafetyLimits {
        let mut velocity = [0.0; NUM_JOINTS];
        for (v, j) in velocity.iter_mut().zip(self.model.joints()) {
            *v = j.velocity_limit;
        }
        SafetyLimits {
            cfg: self.settings.deploy.safety.clone(),
            lower: self.model.lower_limits(),
            upper: self.model.upper_limits(),
            velocity,
        }
    }

    /// The actor's input (once per kit: it owns the task observation).
    pub fn input(&mut self) -> anyhow::Result<DeployInput> {
        let observation = self
            .observation
            .take()
            .ok_or_else(|| anyhow::anyhow!("this deploy kit's input was already built"))?;
        Ok(DeployInput::new(
            &self.settings.observation,
            observation,
            self.build.task_obs_in_history,
            (self.build.make_env)(0)?,
            self.model.clone(),
            self.mapping.q_default,
            self.dt,
            self.settings.learn.seed,
        ))
    }

    /// A runtime for `actor`, whose input layout must be `expected` when given (a policy's).
    pub fn runtime(
        &mut self,
        actor: Box<dyn Actor>,
        expected: Option<&ObsSchema>,
    ) -> anyhow::Result<DeployRuntime> {
        self.runtime_with(|have| {
            if let Some(want) = expected {
                anyhow::ensure!(
                    have == want,
                    "the policy was trained on another actor input than this configuration builds ({} values against {}): pass the config it was trained with (--config models/<task>/config.toml)",
                    want.dim(),
                    have.dim()
                );
            }
            Ok(actor)
        })
    }

    /// A runtime whose actor `make` builds for the actor input layout this kit builds.
    pub fn runtime_with(
        &mut self,
        make: impl FnOnce(&ObsSchema) -> anyhow::Result<Box<dyn Actor>>,
    ) -> anyhow::Result<DeployRuntime> {
        let input = self.input()?;
        let actor = make(&input.schema())?;
        DeployRuntime::new(self.settings.deploy.clone(), input, actor, self.mapping.clone(), self.limits())
    }

    /// A runtime for a trained policy, its layout checked.
    pub fn policy_runtime(&mut self, policy: InferencePolicy) -> anyhow::Result<DeployRuntime> {
        let want = policy.spec.actor_obs.clone();
        self.runtime(Box::new(policy), Some(&want))
    }

    /// A runtime for an ONNX policy from elsewhere, described by the map file at `map`
    /// ([`crate::deploy::foreign`]).
    pub fn onnx_runtime(&mut self, map: &std::path::Path) -> anyhow::Result<DeployRuntime> {
        #[cfg(feature = "onnx-engine")]
        {
            let (names, mapping) = (self.joint_names(), self.mapping.clone());
            self.runtime_with(|schema| {
                let actor = crate::deploy::onnx_engine::OnnxActor::from_map_file(
                    map,
                    schema,
                    &names,
                    mapping.q_default,
                    mapping.action_scale,
                )?;
                Ok(Box::new(actor))
            })
        }
        #[cfg(not(feature = "onnx-engine"))]
        anyhow::bail!(
            "--onnx-policy {}: this physhsi was built without its ONNX engine: build it with `cargo build --release --features onnx-engine`",
            map.display()
        )
    }

    /// A simulated robot in the task's scene (the configuration's scenes and randomization),
    /// its random stream from `seed`.
    pub fn sim_robot(&self, seed: u64) -> anyhow::Result<SimRobot> {
        let mut world = World::new(self.model.clone(), &self.settings.sim)?;
        world.set_default_pose(&self.mapping.q_default);
        let steps = (self.build.episode_length_s / self.dt).ceil() as u32;
        SimRobot::new(
            world,
            (self.build.make_env)(1)?,
            self.settings.randomization.clone(),
            self.mapping.q_default,
            self.mapping.kp,
            steps,
            &self.settings.deploy.perception,
            seed,
        )
    }
}

/// The simulated robot of a rehearsal, recording its perception inputs to `<out>/perception`
/// when `deploy.perception.record_inputs` asks for it.
fn rehearsal_robot(kit: &DeployKit, seed: u64, out_dir: &std::path::Path) -> anyhow::Result<SimRobot> {
    let mut robot = kit.sim_robot(seed)?;
    if kit.settings.deploy.perception.record_inputs {
        robot.record_perception_inputs(&out_dir.join("perception"))?;
    }
    Ok(robot)
}

/// Which robot `physhsi run <task> --mode deploy` drives.
#[derive(Debug, Clone, PartialEq)]
pub enum RobotChoice {
    /// A robot over DDS: a real G1, or `physhsi robot sim` in another process.
    Dds(DdsConfig),
    /// The simulated robot served over DDS by this process (a full rehearsal: the same
    /// messages, CRCs and timing as with a G1).
    Rehearsal(DdsConfig),
    /// The simulated robot in this process, one control period of physics per command, as
    /// fast as the computer runs (no DDS).
    LockStep,
}

impl RobotChoice {
    fn name(&self) -> &'static str {
        match self {
            RobotChoice::Dds(_) => "dds",
            RobotChoice::Rehearsal(_) => "rehearsal",
            RobotChoice::LockStep => "lock-step",
        }
    }
}

/// What to deploy where.
#[derive(Debug, Clone)]
pub struct DeployPlan {
    /// The policy.
    pub policy: PolicySource,
    /// The robot.
    pub robot: RobotChoice,
    /// Episodes to run.
    pub episodes: usize,
    /// Output folder (`deploy.json`, `deploy.mcap`).
    pub out_dir: PathBuf,
}

/// The policy a deploy runs.
#[derive(Debug, Clone)]
pub enum PolicySource {
    /// Ours: a policy file or either learner's checkpoint.
    Native(PathBuf),
    /// An ONNX policy from elsewhere: its map file ([`crate::deploy::foreign`]).
    Onnx(PathBuf),
}

impl PolicySource {
    /// The file it names.
    pub fn path(&self) -> &std::path::Path {
        match self {
            PolicySource::Native(p) | PolicySource::Onnx(p) => p,
        }
    }
}

/// One episode: the runtime's side and, against the simulated robot, the simulator's grade.
#[derive(Debug, Clone, Serialize)]
pub struct DeployEpisodeRow {
    /// What the runtime saw.
    pub runtime: DeployEpisode,
    /// The simulated robot's grade of it.
    pub rehearsal: Option<RehearsalEpisode>,
}

/// `deploy.json`.
#[derive(Debug, Clone, Serialize)]
pub struct DeployReport {
    /// Task name.
    pub task: String,
    /// The policy file.
    pub policy: String,
    /// `dds`, `rehearsal` or `lock-step`.
    pub robot: String,
    /// Per episode.
    pub episodes: Vec<DeployEpisodeRow>,
    /// Successful rehearsal episodes over graded ones (`None` on a real robot).
    pub success_rate: Option<f32>,
    /// Tick timing over the whole run.
    pub timing: TickStats,
    /// The served simulated robot's counters (rehearsal only).
    pub served: Option<ServeStats>,
    /// The simulated robot's own failures (rehearsals, lock-step or over DDS).
    pub simulator: Option<SimulatorCounters>,
    /// States the runtime dropped for a wrong CRC (over DDS).
    pub states_bad_crc: Option<u64>,
    /// The deploy log.
    pub log: String,
}

/// What went wrong inside the simulated robot over a run (each also logged).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SimulatorCounters {
    /// Physics blow-ups (each ended its episode or reset the scene).
    pub blow_ups: u64,
    /// Localizations the perception chain failed to produce.
    pub perception_failures: u64,
}

impl SimulatorCounters {
    /// The counters of `robot` so far.
    pub fn of(robot: &SimRobot) -> Self {
        Self { blow_ups: robot.blow_ups(), perception_failures: robot.perception_failures() }
    }
}

/// Seconds to wait for the other side's DDS endpoints.
const DISCOVERY_TIMEOUT: Duration = Duration::from_secs(15);

/// Runs `plan.episodes` episodes of the policy on the chosen robot and writes `deploy.json` and
/// `deploy.mcap` into `plan.out_dir`. `stop` is the operator's stop.
pub fn deploy(
    task: &dyn Task,
    task_name: &str,
    settings: &RunSettings,
    assets: &Assets,
    plan: &DeployPlan,
    stop: &AtomicBool,
) -> anyhow::Result<DeployReport> {
    anyhow::ensure!(plan.episodes > 0, "--episodes must be at least 1");
    let mut kit = DeployKit::new(task, settings, assets)?;
    let mut runtime = match &plan.policy {
        PolicySource::Native(path) => kit.policy_runtime(InferencePolicy::load(path)?)?,
        PolicySource::Onnx(map) => kit.onnx_runtime(map)?,
    };
    std::fs::create_dir_all(&plan.out_dir)?;
    let log_path = plan.out_dir.join("deploy.mcap");
    let seed = settings.learn.seed.wrapping_add(1000);
    let mut timer = TickTimer::default();
    let mut rows: Vec<DeployEpisodeRow> = Vec::new();
    let mut served = None;
    let mut simulator = None;
    let mut states_bad_crc = None;
    let clock: Arc<dyn Clock> = match plan.robot {
        RobotChoice::LockStep => Arc::new(SteppedClock::default()),
        _ => Arc::new(MonotonicClock::new()),
    };
    let mut log = McapDeployLog::create(&log_path, clock.now())?;
    // Runs episodes until `plan.episodes` are done. Against the simulated robot (`graded`
    // lists what it graded so far) they are graded ones: an episode the runtime stopped before
    // the gantry came down is retried, up to twice the episodes asked for in all.
    let mut run = |link: &mut dyn RobotLink,
                   log: &mut McapDeployLog,
                   graded: Option<&dyn Fn() -> anyhow::Result<usize>>,
                   grade: &dyn Fn(usize) -> anyhow::Result<Option<RehearsalEpisode>>|
     -> anyhow::Result<()> {
        let done = |rows: &[DeployEpisodeRow]| match graded {
            Some(_) => rows.iter().filter(|r| r.rehearsal.is_some()).count(),
            None => rows.len(),
        };
        while done(&rows) < plan.episodes && rows.len() < 2 * plan.episodes {
            tracing::info!(episode = done(&rows) + 1, of = plan.episodes, "deploy episode");
            let before = graded.map(|g| g()).transpose()?;
            let runtime_side = runtime.run_episode(link, clock.clone(), stop, log, &mut timer)?;
            let rehearsal = match (before, graded) {
                (Some(b), Some(g)) if g()? > b => grade(b)?,
                _ => None,
            };
            rows.push(DeployEpisodeRow { runtime: runtime_side, rehearsal });
            if stop.load(Ordering::Acquire) {
                break;
            }
        }
        Ok(())
    };
    match &plan.robot {
        RobotChoice::Dds(cfg) => {
            let mut link = DdsLink::connect(cfg, clock.clone(), DISCOVERY_TIMEOUT)?;
            run(&mut link, &mut log, None, &|_| Ok(None))?;
            states_bad_crc = Some(link.bad_crc());
        }
        RobotChoice::LockStep => {
            let mut link = LockStepLink::new(rehearsal_robot(&kit, seed, &plan.out_dir)?, clock.clone());
            let shared = link.handle();
            let count = || shared.with_robot(|r| r.results().len());
            let grade = |k: usize| shared.with_robot(|r| r.results().get(k).cloned());
            run(&mut link, &mut log, Some(&count), &grade)?;
            shared.with_robot(SimRobot::finish_perception_log)??;
            simulator = Some(shared.with_robot(|r| SimulatorCounters::of(r))?);
        }
        RobotChoice::Rehearsal(cfg) => {
            let robot = Arc::new(Mutex::new(rehearsal_robot(&kit, seed, &plan.out_dir)?));
            let quit = Arc::new(AtomicBool::new(false));
            let server = {
                let (robot, quit, cfg) = (robot.clone(), quit.clone(), cfg.clone());
                std::thread::Builder::new()
                    .name("physhsi-sim-robot".into())
                    .spawn(move || dds::serve(robot, &cfg, DISCOVERY_TIMEOUT, &quit, |_| false))?
            };
            let lock = || robot.lock().map_err(|_| anyhow::anyhow!("the simulated robot's lock is poisoned"));
            let count = || Ok(lock()?.results().len());
            let grade = |k: usize| Ok(lock()?.results().get(k).cloned());
            let result = DdsLink::connect(cfg, clock.clone(), DISCOVERY_TIMEOUT).and_then(|mut link| {
                run(&mut link, &mut log, Some(&count), &grade)?;
                states_bad_crc = Some(link.bad_crc());
                Ok(())
            });
            quit.store(true, Ordering::Release);
            let stats =
                server.join().map_err(|_| anyhow::anyhow!("the simulated robot's thread panicked"))??;
            result?;
            served = Some(stats);
            lock()?.finish_perception_log()?;
            simulator = Some(SimulatorCounters::of(&*lock()?));
        }
    }
    log.finish()?;
    let grades: Vec<bool> = rows.iter().filter_map(|r| r.rehearsal.as_ref()?.success).collect();
    let episodes = rows;
    let report = DeployReport {
        task: task_name.to_string(),
        policy: plan.policy.path().display().to_string(),
        robot: plan.robot.name().to_string(),
        success_rate: (!grades.is_empty())
            .then(|| grades.iter().filter(|&&s| s).count() as f32 / grades.len() as f32),
        episodes,
        timing: timer.stats(),
        served,
        simulator,
        states_bad_crc,
        log: log_path.display().to_string(),
    };
    physhsi_files::write_atomic(
        &plan.out_dir.join("deploy.json"),
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    Ok(report)
}
