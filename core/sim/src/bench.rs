//! `physhsi bench sim`: physics and control steps per second of batched worlds for three scenes,
//! over env counts and thread counts.
//!
//! Each run builds its own rayon pool with the requested thread count, warms up for 5 control
//! steps, then times `--steps` control steps of all envs with zero actions. Envs are put back to
//! the default standing state every 50 control steps (1 s), because a passive robot topples after
//! about a second and the benchmark should measure mostly standing contact, like an RL episode
//! start.
//!
//! The machine this project runs on is a shared 2-core VM, so wall-clock rates depend on the other
//! load. Every run therefore also reports the CPU time its pool threads actually got (their
//! `/proc/thread-self/schedstat` run times, Linux only) and the rate per CPU-second, which is the
//! per-core throughput independent of how busy the machine was.
//!
//! With `--mujoco <python>` the standing scene is also run in MuJoCo in the same invocation
//! (`tools/mujoco/bench_standing.py`: the G1 from the same URDF with this binary's joint table —
//! gains, efforts, default pose — the same PD law, physics step and resets, one thread), and the
//! report gives the per-core ratio side by side.

use crate::batch::SimBatch;
use crate::config::SimConfig;
use crate::error::{Result, SimError};
use crate::model::{G1Model, ModelOptions, NUM_JOINTS};
use physhsi_math::{Quat, Vec3};
use std::sync::Arc;
use std::time::Instant;

/// The benchmark scenes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scene {
    /// The G1 alone on the ground.
    Standing,
    /// The G1 and a chair seat (static box) behind it.
    Chair,
    /// The G1, a dynamic box resting on a platform, and a second platform.
    BoxPlatforms,
}

impl Scene {
    /// All scenes in report order.
    pub const ALL: [Scene; 3] = [Scene::Standing, Scene::Chair, Scene::BoxPlatforms];

    fn name(self) -> &'static str {
        match self {
            Scene::Standing => "standing",
            Scene::Chair => "chair",
            Scene::BoxPlatforms => "box_platforms",
        }
    }

    fn populate(self, batch: &mut SimBatch) -> Result<()> {
        for w in batch.worlds_mut() {
            match self {
                Scene::Standing => {}
                Scene::Chair => {
                    w.add_static_box(
                        "chair",
                        Vec3::new(0.2, 0.2, 0.005),
                        Vec3::new(-0.35, 0.0, 0.45),
                        Quat::identity(),
                    )?;
                }
                Scene::BoxPlatforms => {
                    let plat = Vec3::new(0.2, 0.2, 0.01);
                    w.add_static_box("platform", plat, Vec3::new(0.6, 0.0, 0.3), Quat::identity())?;
                    w.add_static_box("target_platform", plat, Vec3::new(-0.6, 0.8, 0.2), Quat::identity())?;
                    w.add_dynamic_box(
                        "box",
                        Vec3::new(0.15, 0.15, 0.125),
                        50.0,
                        Vec3::new(0.6, 0.0, 0.3 + 0.01 + 0.125),
                        Quat::identity(),
                    )?;
                }
            }
        }
        Ok(())
    }
}

/// Command-line arguments of `physhsi bench sim`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Env counts to run, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1,64,256")]
    pub envs: Vec<usize>,
    /// Thread counts to run, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Timed control steps per run (each is `decimation` physics steps).
    #[arg(long, default_value_t = 50)]
    pub steps: usize,
    /// Scenes to run, comma separated (default: all three).
    #[arg(long, value_delimiter = ',', value_enum)]
    pub scenes: Vec<Scene>,
    /// Override the solver iterations per substep.
    #[arg(long)]
    pub solver_iterations: Option<usize>,
    /// Turn the robot's self-collision off.
    #[arg(long)]
    pub no_self_collision: bool,
    /// Also run the standing scene in MuJoCo with this Python interpreter (it needs the
    /// `mujoco` and `numpy` packages), for the side-by-side ratio.
    #[arg(long, value_name = "PYTHON")]
    pub mujoco: Option<std::path::PathBuf>,
    /// Print one JSON document on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The MuJoCo reference of one env count (standing scene, one thread).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct MujocoRun {
    /// MuJoCo version.
    pub mujoco: String,
    /// Number of envs (stepped one after the other).
    pub envs: usize,
    /// Physics steps per wall-clock second.
    pub physics_steps_per_s: f64,
    /// Physics steps per CPU second of the Python process.
    pub physics_steps_per_cpu_s: Option<f64>,
    /// Our standing scene's physics steps per CPU second with 1 thread at the same env count,
    /// over MuJoCo's (per core; `None` without that run).
    pub ratio_per_core: Option<f64>,
}

/// The MuJoCo reference script, found from this crate's folder (a source checkout).
const MUJOCO_SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tools/mujoco/bench_standing.py");

/// Runs the MuJoCo standing reference for `envs` envs with `python`.
fn mujoco_reference(
    python: &std::path::Path,
    assets: &physhsi_assets::Assets,
    envs: usize,
    steps: usize,
    cfg: &SimConfig,
    self_collision: bool,
) -> Result<MujocoRun> {
    let bad = |why: String| SimError::input("bench --mujoco", why);
    let mut cmd = std::process::Command::new(python);
    let physhsi = std::env::current_exe().map_err(|e| bad(format!("cannot locate this binary: {e}")))?;
    cmd.arg(MUJOCO_SCRIPT)
        .arg("--assets")
        .arg(assets.root())
        .arg("--physhsi")
        .arg(physhsi)
        .args(["--envs", &envs.to_string(), "--steps", &steps.to_string()])
        .args(["--decimation", &cfg.decimation.to_string()]);
    if !self_collision {
        cmd.arg("--no-self-collision");
    }
    let out = cmd.output().map_err(|e| bad(format!("cannot run {}: {e}", python.display())))?;
    if !out.status.success() {
        return Err(bad(format!(
            "{} {MUJOCO_SCRIPT} failed ({}): {}",
            python.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| {
        bad(format!("unreadable output of {MUJOCO_SCRIPT}: {e}: {}", String::from_utf8_lossy(&out.stdout)))
    })
}

/// One measured configuration.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRun {
    /// Scene name.
    pub scene: &'static str,
    /// Number of envs.
    pub envs: usize,
    /// Rayon threads.
    pub threads: usize,
    /// World physics substeps per second, summed over envs.
    pub physics_steps_per_s: f64,
    /// Control (policy) steps per second, summed over envs.
    pub control_steps_per_s: f64,
    /// Timed wall-clock seconds.
    pub seconds: f64,
    /// Blow-ups during the timed steps.
    pub blow_ups: u64,
    /// CPU seconds used by the process's threads during the timed steps (`None` off Linux).
    pub cpu_seconds: Option<f64>,
    /// Physics steps per CPU-second: per-core throughput, independent of machine load.
    pub physics_steps_per_cpu_s: Option<f64>,
}

/// The benchmark report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    /// Solver iterations used.
    pub solver_iterations: usize,
    /// Whether self-collision was on.
    pub self_collision: bool,
    /// Every run.
    pub runs: Vec<BenchRun>,
    /// The MuJoCo standing reference per env count (with `--mujoco`).
    pub mujoco: Vec<MujocoRun>,
}

impl BenchReport {
    /// The report as one JSON document.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// The report as a plain-text table.
    pub fn table(&self) -> String {
        let mut s = format!(
            "solver iterations {}, self-collision {}\n{:<14} {:>5} {:>7} {:>12} {:>12} {:>14}\n",
            self.solver_iterations,
            self.self_collision,
            "scene",
            "envs",
            "threads",
            "physics/s",
            "control/s",
            "physics/cpu-s"
        );
        for r in &self.runs {
            let per_cpu = r.physics_steps_per_cpu_s.map_or("n/a".to_string(), |v| format!("{v:.0}"));
            s += &format!(
                "{:<14} {:>5} {:>7} {:>12.0} {:>12.0} {:>14}\n",
                r.scene, r.envs, r.threads, r.physics_steps_per_s, r.control_steps_per_s, per_cpu
            );
        }
        for m in &self.mujoco {
            let ratio = m.ratio_per_core.map_or("n/a".to_string(), |r| format!("{r:.2}×"));
            let per_cpu = m.physics_steps_per_cpu_s.map_or("n/a".to_string(), |v| format!("{v:.0}"));
            s += &format!(
                "MuJoCo {} standing, {} envs, 1 thread: {:.0} physics/s, {per_cpu} physics/cpu-s; ours per core: {ratio}\n",
                m.mujoco, m.envs, m.physics_steps_per_s
            );
        }
        s
    }
}

/// Runs the benchmark.
pub fn run(args: &BenchArgs) -> Result<BenchReport> {
    let assets = physhsi_assets::Assets::locate()?;
    let model = G1Model::load(&assets, &ModelOptions { self_collision: !args.no_self_collision })?;
    let mut cfg = SimConfig::default();
    if let Some(it) = args.solver_iterations {
        cfg.solver_iterations = it;
    }
    cfg.validate()?;
    let scenes = if args.scenes.is_empty() { Scene::ALL.to_vec() } else { args.scenes.clone() };
    let mut runs = Vec::new();
    for &scene in &scenes {
        for &envs in &args.envs {
            for &threads in &args.threads {
                runs.push(run_one(&model, &cfg, scene, envs, threads, args.steps)?);
            }
        }
    }
    let mut mujoco = Vec::new();
    if let Some(python) = &args.mujoco {
        for &envs in &args.envs {
            let mut m = mujoco_reference(python, &assets, envs, args.steps, &cfg, !args.no_self_collision)?;
            let ours = runs
                .iter()
                .find(|r| r.scene == Scene::Standing.name() && r.envs == envs && r.threads == 1)
                .and_then(|r| r.physics_steps_per_cpu_s);
            m.ratio_per_core = ours.zip(m.physics_steps_per_cpu_s).map(|(a, b)| a / b);
            mujoco.push(m);
        }
    }
    Ok(BenchReport {
        solver_iterations: cfg.solver_iterations,
        self_collision: !args.no_self_collision,
        runs,
        mujoco,
    })
}

fn run_one(
    model: &Arc<G1Model>,
    cfg: &SimConfig,
    scene: Scene,
    envs: usize,
    threads: usize,
    steps: usize,
) -> Result<BenchRun> {
    if threads == 0 || steps == 0 {
        return Err(SimError::config("bench --threads/--steps", 0, "values ≥ 1"));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::config("bench --threads", threads, &format!("a buildable pool ({e})")))?;
    let mut batch = SimBatch::new(model.clone(), cfg, envs, 0)?;
    scene.populate(&mut batch)?;
    let actions = vec![[0.0f32; NUM_JOINTS]; envs];
    pool.install(|| -> Result<BenchRun> {
        for _ in 0..5 {
            batch.step(&actions)?;
        }
        let before = batch.stats().blow_ups;
        let cpu_before = pool_cpu_seconds(&pool);
        let start = Instant::now();
        for k in 0..steps {
            if k % 50 == 49 {
                batch.worlds_mut().iter_mut().for_each(|w| w.reset_to_default());
            }
            batch.step(&actions)?;
        }
        let seconds = start.elapsed().as_secs_f64();
        let cpu_seconds = cpu_before.zip(pool_cpu_seconds(&pool)).map(|(a, b)| b - a).filter(|c| *c > 0.0);
        let physics_steps = (envs * steps * cfg.decimation) as f64;
        let control = (envs * steps) as f64 / seconds;
        tracing::info!(scene = scene.name(), envs, threads, control, "bench run");
        Ok(BenchRun {
            scene: scene.name(),
            envs,
            threads,
            physics_steps_per_s: control * cfg.decimation as f64,
            control_steps_per_s: control,
            seconds,
            blow_ups: batch.stats().blow_ups - before,
            cpu_seconds,
            physics_steps_per_cpu_s: cpu_seconds.map(|c| physics_steps / c),
        })
    })
}

/// CPU time (s) consumed so far by the threads of `pool`, each reading its own
/// `/proc/thread-self/schedstat` (first field: nanoseconds on a CPU). `None` where unavailable.
fn pool_cpu_seconds(pool: &rayon::ThreadPool) -> Option<f64> {
    let per_thread: Vec<Option<u64>> = pool.broadcast(|_| {
        let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
        text.split_whitespace().next()?.parse::<u64>().ok()
    });
    let total: Option<u64> = per_thread.into_iter().sum();
    total.map(|ns| ns as f64 * 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A MuJoCo reference that cannot run is an error naming the flag and the interpreter, after
    /// our own runs (which it does not replace).
    #[test]
    fn a_missing_mujoco_interpreter_is_named() {
        let Some(_assets) = physhsi_assets::for_test("a_missing_mujoco_interpreter_is_named") else { return };
        let args = BenchArgs {
            envs: vec![1],
            threads: vec![1],
            steps: 1,
            scenes: vec![Scene::Standing],
            solver_iterations: None,
            no_self_collision: false,
            mujoco: Some("/nonexistent/python3".into()),
            json: true,
        };
        let err = run(&args).unwrap_err().to_string();
        assert!(err.contains("--mujoco") && err.contains("/nonexistent/python3"), "{err}");
    }
}
