//! `physhsi data contact-fidelity <skill-yaml>`: how firmly the simulated feet hold the ground,
//! measured beside the physics settings' speed, and against MuJoCo on the same starts.
//!
//! A walking policy that tracks well with its pelvis held in the air can still slide and spin
//! its stance feet once they carry the robot (issue 12, item 6): that gap is in contact, so it is
//! measured where the feet are loaded. For every clip of one skill (default `loco`) and
//! `--phases` start times, the robot starts in the clip's state (joints, joint and root
//! velocities, re-grounded; the clip's object is left out: the measure is about feet on flat
//! ground) and tracks the clip open-loop for `--seconds`: at each 50 Hz control step the PD
//! targets are the clip's joints at that time. Open-loop, the robot falls within a second, and
//! a falling robot's feet measure the fall, not the contact; so a soft harness
//! ([`PelvisHarness`], `--harness …`) carries the pelvis along the clip's root trajectory
//! (pose and velocity) while the legs track the clip's joints and carry the weight. Per control
//! step and foot it records the
//! `*_ankle_roll_link` origin, that link's heading and the foot's contact normal force.
//!
//! A foot is *in stance* over a control step when its normal force exceeds
//! [`STANCE_FORCE_N`] at both ends of the step; its *slip* is then the horizontal speed of the
//! link origin over the step and its *yaw rate* the wrapped change of heading over the step.
//! A rollout stops counting when the robot has fallen (pelvis below [`UPRIGHT_MIN_HEIGHT`] or
//! tilted more than [`UPRIGHT_MAX_TILT`]). Reported: mean, median and 90th percentile of slip
//! (m/s) and yaw rate (°/s) over all stance samples, the time upright, and the physics steps
//! per second the rollouts ran at (one thread), so each setting's fidelity and speed stand side
//! by side. `--set sim.KEY=VALUE` changes the physics settings of the measured run. The clip's
//! own feet (its kinematics, through our model's forward kinematics) over our stance steps give
//! the floor: the slip that is in the data, not in the simulator.
//!
//! With `--mujoco <python>` the same starts and PD targets are run in MuJoCo in the same
//! invocation (`tools/mujoco/contact_fidelity.py`: the G1 built from the same URDF with this
//! binary's joint table, explicit PD at the same step; the script computes the same statistics
//! by the same definitions). The robots' collision shapes differ: ours are oriented boxes, the
//! MuJoCo model uses the URDF meshes' convex hulls.

use crate::config::{layered, parse_set, section, to_table};
use clap::Args;
use physhsi_assets::Assets;
use physhsi_files::say;
use physhsi_math::{Quat, Vec3, heading, quat_from_xyzw, wrap_angle};
use physhsi_motion::library::{LibraryOptions, MotionLib, MotionState};
use physhsi_motion::skills::SkillConfig;
use physhsi_sim::{Body, G1Model, Link, ModelOptions, PelvisHarness, RobotStateWrite, SimConfig, World};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// A foot carries weight when its contact normal force is above this (N; ≈ 15 % of the G1's
/// weight).
pub const STANCE_FORCE_N: f32 = 50.0;
/// The clip plants a foot over a control step when its `*_ankle_roll_link` moves slower than
/// this horizontally (m/s).
pub const CLIP_PLANTED_SPEED: f32 = 0.1;
/// A pelvis below this height (m) has fallen.
pub const UPRIGHT_MIN_HEIGHT: f32 = 0.5;
/// A pelvis whose z axis is further than this from the vertical (rad) has fallen.
pub const UPRIGHT_MAX_TILT: f32 = 0.8;
/// The harness's default gains (N/m, N·s/m, N·m/rad, N·m·s/rad): soft enough that the feet
/// carry the robot (1 cm of height error is 20 N, 6 % of its weight), damped within the 5 ms
/// explicit step's stability on the pelvis alone.
pub const HARNESS: [f32; 4] = [2000.0, 200.0, 500.0, 10.0];

/// Arguments of `data contact-fidelity`.
#[derive(Debug, Clone, Args)]
pub struct ContactFidelityArgs {
    /// A released skill config (`data/physhsi/config/<task>.yaml`).
    pub skill_config: PathBuf,
    /// The skill whose clips are replayed.
    #[arg(long, default_value = "loco")]
    pub skill: String,
    /// Start phases per clip, spread over the clip.
    #[arg(long, default_value_t = 4)]
    pub phases: usize,
    /// Length of each open-loop replay (s).
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f32,
    /// The harness's gains: stiffness (N/m), damping (N·s/m), angular stiffness (N·m/rad),
    /// angular damping (N·m·s/rad); `0,0,0,0` replays without it.
    #[arg(long, value_delimiter = ',', default_values_t = HARNESS)]
    pub harness: Vec<f32>,
    /// A physics setting of the measured run, `sim.KEY=VALUE` (repeatable), e.g.
    /// `--set sim.solver_iterations=4 --set sim.friction_in_bias_pass=true`.
    #[arg(long = "set", value_name = "sim.KEY=VALUE")]
    pub sets: Vec<String>,
    /// Also run the same starts in MuJoCo with this Python interpreter (it needs the `mujoco`
    /// and `numpy` packages).
    #[arg(long, value_name = "PYTHON")]
    pub mujoco: Option<PathBuf>,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// One foot at the end of a control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootSample {
    /// `*_ankle_roll_link` origin (world, m).
    pub pos: Vec3,
    /// That link's heading (rad).
    pub yaw: f32,
    /// Contact normal force on the foot (N).
    pub force: f32,
}

/// The stance steps of one foot's `track` (samples one control step apart): step `i` (from
/// sample `i` to `i + 1`) is stance when the clip plants the foot over it (`planted[i]`) and the
/// foot carries more than [`STANCE_FORCE_N`] at both ends.
pub fn stance_steps(track: &[FootSample], planted: &[bool]) -> Vec<usize> {
    track
        .windows(2)
        .zip(planted)
        .enumerate()
        .filter(|(_, (w, planted))| **planted && w[0].force > STANCE_FORCE_N && w[1].force > STANCE_FORCE_N)
        .map(|(i, _)| i)
        .collect()
}

/// Slip speeds (m/s) and yaw rates (rad/s) of `track` over `steps` (indices of
/// [`stance_steps`]), samples `control_dt` apart.
pub fn foot_motion(track: &[FootSample], steps: &[usize], control_dt: f32) -> (Vec<f32>, Vec<f32>) {
    steps
        .iter()
        .map(|&i| {
            let (a, b) = (&track[i], &track[i + 1]);
            ((b.pos - a.pos).xy().norm() / control_dt, wrap_angle(b.yaw - a.yaw).abs() / control_dt)
        })
        .unzip()
}

/// Mean, median and 90th percentile (nearest rank) of `v`; zeros when it is empty.
fn summary(mut v: Vec<f32>) -> [f32; 3] {
    if v.is_empty() {
        return [0.0; 3];
    }
    v.sort_by(f32::total_cmp);
    let rank = |p: f32| v[((v.len() - 1) as f32 * p).round() as usize];
    [v.iter().sum::<f32>() / v.len() as f32, rank(0.5), rank(0.9)]
}

/// The statistics of one simulator over all rollouts (the same fields the MuJoCo script
/// prints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FootStats {
    /// Rollouts run.
    pub rollouts: usize,
    /// Rollouts that fell before their end.
    pub fell: usize,
    /// Mean time upright per rollout (s).
    pub upright_s_mean: f32,
    /// Stance samples (foot-steps) counted.
    pub stance_samples: usize,
    /// Stance-foot slip (m/s): mean, median, 90th percentile.
    pub slip_m_s: [f32; 3],
    /// Stance-foot yaw rate (°/s): mean, median, 90th percentile.
    pub yaw_rate_deg_s: [f32; 3],
    /// Physics steps per wall-clock second of the rollouts (one thread).
    pub physics_steps_per_s: f64,
}

/// One start and the PD targets that follow it, as the MuJoCo script reads them.
#[derive(Debug, Clone, Serialize)]
struct Start {
    clip: String,
    t0: f32,
    root_pos: [f32; 3],
    /// (w, x, y, z).
    root_quat_wxyz: [f32; 4],
    root_lin_vel_world: [f32; 3],
    root_ang_vel_world: [f32; 3],
    q: Vec<f32>,
    qd: Vec<f32>,
    /// One row of 29 joint targets per control step.
    targets: Vec<Vec<f32>>,
    /// The clip's root at the end of each control step: position, orientation (w, x, y, z),
    /// linear and angular velocity (world).
    root_targets: Vec<[f32; 13]>,
    /// Per control step, whether the clip plants the left and the right foot over it.
    planted: Vec<[bool; 2]>,
    /// The clip's own feet at the start and the end of each control step (forces 0).
    #[serde(skip)]
    clip_feet: [Vec<FootSample>; 2],
}

/// The scenario file of the MuJoCo run.
#[derive(Debug, Clone, Serialize)]
struct Scenario<'a> {
    physics_dt: f32,
    substeps: usize,
    /// rapier's coefficient between a robot collider and the ground (the mean of the two).
    friction: f32,
    /// The harness's gains (N/m, N·s/m, N·m/rad, N·m·s/rad).
    harness: [f32; 4],
    stance_force_n: f32,
    upright_min_height: f32,
    upright_max_tilt: f32,
    starts: &'a [Start],
}

/// What the command reports.
#[derive(Debug, Clone, Serialize)]
pub struct ContactFidelity {
    /// The skill replayed.
    pub skill: String,
    /// The physics settings that differ from the defaults (`sim.KEY=VALUE`).
    pub settings: Vec<String>,
    /// The harness's gains (N/m, N·s/m, N·m/rad, N·m·s/rad).
    pub harness: [f32; 4],
    /// Ours.
    pub physhsi: FootStats,
    /// The clip's own feet over our stance steps (kinematic; the fall, time and speed fields
    /// are ours).
    pub clip_floor: FootStats,
    /// MuJoCo on the same starts (with `--mujoco`).
    pub mujoco: Option<MujocoStats>,
}

/// The MuJoCo script's output.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MujocoStats {
    /// MuJoCo version.
    pub mujoco: String,
    /// Its statistics.
    pub stats: FootStats,
}

/// The physics settings of the measured run: the defaults with `sets` applied (keys under
/// `sim.`), validated.
pub fn sim_config(sets: &[String]) -> anyhow::Result<SimConfig> {
    let mut parsed = Vec::with_capacity(sets.len());
    for expr in sets {
        let (key, value) = parse_set(expr)?;
        anyhow::ensure!(
            key.starts_with("sim."),
            "--set {expr}: only physics settings (`sim.KEY=VALUE`) apply to this measure"
        );
        parsed.push((key, value));
    }
    let mut defaults = toml::Table::new();
    defaults.insert("sim".into(), toml::Value::Table(to_table("sim", &SimConfig::default())?));
    let cfg: SimConfig = section(&layered(defaults, None, &parsed)?, "sim")?;
    cfg.validate()?;
    Ok(cfg)
}

/// The feet of `world` now.
fn feet(world: &World) -> [FootSample; 2] {
    [(Link::LeftAnkleRoll, Body::LeftFoot), (Link::RightAnkleRoll, Body::RightFoot)].map(|(link, body)| {
        let (pos, rot) = world.link_pose(link);
        FootSample { pos, yaw: heading(&rot), force: world.contact_force(body) }
    })
}

fn upright(world: &World) -> bool {
    let r = world.robot();
    let tilt = (r.root_rot * Vec3::z()).z.clamp(-1.0, 1.0).acos();
    r.root_pos.z > UPRIGHT_MIN_HEIGHT && tilt < UPRIGHT_MAX_TILT
}

/// The feet of the clip's state `s` by `model`'s forward kinematics.
fn clip_feet(model: &G1Model, s: &MotionState) -> [FootSample; 2] {
    let mut q = [0.0; 29];
    q.copy_from_slice(&s.joint_pos);
    [Link::LeftAnkleRoll, Link::RightAnkleRoll].map(|link| {
        let (p, r) = model.link_pose_in_pelvis(link, &q);
        FootSample { pos: s.root_pos + s.root_rot * p, yaw: heading(&(s.root_rot * r)), force: 0.0 }
    })
}

/// The starts of `skill`'s clips with their PD and harness targets.
fn starts(
    model: &G1Model,
    lib: &MotionLib,
    skill: &str,
    phases: usize,
    steps: usize,
    control_dt: f32,
) -> anyhow::Result<Vec<Start>> {
    let Some(skill_index) = lib.skills().iter().position(|s| s.name == skill) else {
        let names: Vec<&str> = lib.skills().iter().map(|s| s.name.as_str()).collect();
        anyhow::bail!("--skill {skill}: the skill config has no such skill (it has {})", names.join(", "));
    };
    let wxyz = |s: &MotionState| {
        let q = s.root_rot.quaternion();
        [q.w, q.i, q.j, q.k]
    };
    let mut out = Vec::new();
    for (i, c) in lib.clips().iter().enumerate().filter(|(_, c)| c.skill == skill_index) {
        let usable = (lib.duration(i) - steps as f32 * control_dt).max(0.0);
        for p in 0..phases {
            let t0 = usable * p as f32 / phases as f32;
            let s = lib.state(i, t0, true);
            let ahead: Vec<MotionState> =
                (1..=steps).map(|k| lib.state(i, t0 + k as f32 * control_dt, true)).collect();
            let root_targets = ahead
                .iter()
                .map(|a| {
                    let mut row = [0.0; 13];
                    row[..3].copy_from_slice(a.root_pos.as_slice());
                    row[3..7].copy_from_slice(&wxyz(a));
                    row[7..10].copy_from_slice(a.lin_vel.as_slice());
                    row[10..].copy_from_slice(a.ang_vel.as_slice());
                    row
                })
                .collect();
            let mut feet: [Vec<FootSample>; 2] = [Vec::new(), Vec::new()];
            for state in std::iter::once(&s).chain(&ahead) {
                for (track, foot) in feet.iter_mut().zip(clip_feet(model, state)) {
                    track.push(foot);
                }
            }
            let planted = (0..steps)
                .map(|k| {
                    std::array::from_fn(|f| {
                        (feet[f][k + 1].pos - feet[f][k].pos).xy().norm() / control_dt < CLIP_PLANTED_SPEED
                    })
                })
                .collect();
            out.push(Start {
                clip: c.clip.name.clone(),
                t0,
                root_pos: s.root_pos.into(),
                root_quat_wxyz: wxyz(&s),
                root_lin_vel_world: s.lin_vel.into(),
                root_ang_vel_world: s.ang_vel.into(),
                q: s.joint_pos,
                qd: s.joint_vel,
                targets: ahead.into_iter().map(|a| a.joint_pos).collect(),
                root_targets,
                planted,
                clip_feet: feet,
            });
        }
    }
    Ok(out)
}

fn quat_wxyz([w, x, y, z]: [f32; 4]) -> Quat {
    quat_from_xyzw([x, y, z, w])
}

/// The harness toward `row` of [`Start::root_targets`] with `gains`; `None` when all are 0.
fn harness_at(row: &[f32; 13], gains: [f32; 4]) -> Option<PelvisHarness> {
    let v = |i: usize| Vec3::new(row[i], row[i + 1], row[i + 2]);
    gains.iter().any(|g| *g != 0.0).then(|| PelvisHarness {
        pos: v(0),
        rot: quat_wxyz([row[3], row[4], row[5], row[6]]),
        lin_vel: v(7),
        ang_vel: v(10),
        stiffness: gains[0],
        damping: gains[1],
        angular_stiffness: gains[2],
        angular_damping: gains[3],
    })
}

/// Replays `start` in a fresh world; returns both feet's tracks over the upright part.
fn replay(
    model: &Arc<G1Model>,
    cfg: &SimConfig,
    gains: [f32; 4],
    start: &Start,
) -> anyhow::Result<[Vec<FootSample>; 2]> {
    let mut world = World::new(model.clone(), cfg)?;
    let mut q = [0.0; 29];
    q.copy_from_slice(&start.q);
    let mut qd = [0.0; 29];
    qd.copy_from_slice(&start.qd);
    world.write_robot_state(&RobotStateWrite {
        root_pos: start.root_pos.into(),
        root_rot: quat_wxyz(start.root_quat_wxyz),
        lin_vel: start.root_lin_vel_world.into(),
        ang_vel: start.root_ang_vel_world.into(),
        q,
        qd,
    })?;
    world.reset_delay_buffer();
    let mut tracks =
        [Vec::with_capacity(start.targets.len() + 1), Vec::with_capacity(start.targets.len() + 1)];
    let record = |tracks: &mut [Vec<FootSample>; 2], world: &World| {
        for (track, foot) in tracks.iter_mut().zip(feet(world)) {
            track.push(foot);
        }
    };
    record(&mut tracks, &world);
    for (target, root) in start.targets.iter().zip(&start.root_targets) {
        q.copy_from_slice(target);
        world.set_pelvis_harness(harness_at(root, gains));
        let action = world.action_for_targets(&q);
        if !world.step(&action).is_ok() || !upright(&world) {
            break;
        }
        record(&mut tracks, &world);
    }
    Ok(tracks)
}

/// Runs our rollouts and summarizes them: ours, and the clip's feet over our stance steps.
fn measure(
    model: &Arc<G1Model>,
    cfg: &SimConfig,
    gains: [f32; 4],
    starts: &[Start],
) -> anyhow::Result<(FootStats, FootStats)> {
    let control_dt = cfg.dt * cfg.decimation as f32;
    let (mut slips, mut yaw_rates, mut clip_slips, mut clip_yaw_rates) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut fell, mut upright_total, mut physics_steps) = (0, 0, 0usize);
    let clock = Instant::now();
    for start in starts {
        let tracks = replay(model, cfg, gains, start)?;
        let upright_steps = tracks[0].len() - 1;
        fell += usize::from(upright_steps < start.targets.len());
        upright_total += upright_steps;
        physics_steps += (upright_steps + 1).min(start.targets.len()) * cfg.decimation;
        for f in 0..2 {
            let planted: Vec<bool> = start.planted.iter().map(|p| p[f]).collect();
            let steps = stance_steps(&tracks[f], &planted);
            for (track, slips, yaw_rates) in [
                (&tracks[f], &mut slips, &mut yaw_rates),
                (&start.clip_feet[f], &mut clip_slips, &mut clip_yaw_rates),
            ] {
                let (s, y) = foot_motion(track, &steps, control_dt);
                slips.extend(s);
                yaw_rates.extend(y.into_iter().map(f32::to_degrees));
            }
        }
    }
    let seconds = clock.elapsed().as_secs_f64();
    let stats = |slips: Vec<f32>, yaw_rates: Vec<f32>| FootStats {
        rollouts: starts.len(),
        fell,
        upright_s_mean: upright_total as f32 * control_dt / starts.len().max(1) as f32,
        stance_samples: slips.len(),
        slip_m_s: summary(slips),
        yaw_rate_deg_s: summary(yaw_rates),
        physics_steps_per_s: physics_steps as f64 / seconds.max(1e-9),
    };
    Ok((stats(slips, yaw_rates), stats(clip_slips, clip_yaw_rates)))
}

/// The MuJoCo script, found from this crate's folder (a source checkout).
const MUJOCO_SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tools/mujoco/contact_fidelity.py");

/// Runs the starts in MuJoCo with `python`.
fn mujoco(
    python: &Path,
    assets: &Assets,
    cfg: &SimConfig,
    harness: [f32; 4],
    starts: &[Start],
) -> anyhow::Result<MujocoStats> {
    let scenario = Scenario {
        physics_dt: cfg.dt,
        substeps: cfg.decimation,
        friction: 0.5 * (cfg.ground_friction + cfg.default_friction),
        harness,
        stance_force_n: STANCE_FORCE_N,
        upright_min_height: UPRIGHT_MIN_HEIGHT,
        upright_max_tilt: UPRIGHT_MAX_TILT,
        starts,
    };
    let dir = tempfile::tempdir()?;
    let file = dir.path().join("scenario.json");
    std::fs::write(&file, serde_json::to_vec(&scenario)?)?;
    let physhsi = std::env::current_exe()?;
    let out = std::process::Command::new(python)
        .arg(MUJOCO_SCRIPT)
        .arg("--assets")
        .arg(assets.root())
        .arg("--physhsi")
        .arg(physhsi)
        .arg("--scenario")
        .arg(&file)
        .output()
        .map_err(|e| anyhow::anyhow!("--mujoco: cannot run {}: {e}", python.display()))?;
    anyhow::ensure!(
        out.status.success(),
        "--mujoco: {} {MUJOCO_SCRIPT} failed ({}): {}",
        python.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr).trim()
    );
    serde_json::from_slice(&out.stdout).map_err(|e| {
        anyhow::anyhow!(
            "--mujoco: unreadable output of {MUJOCO_SCRIPT}: {e}: {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// Runs the measure.
pub fn study(args: &ContactFidelityArgs) -> anyhow::Result<ContactFidelity> {
    anyhow::ensure!(args.phases > 0, "--phases must be at least 1");
    anyhow::ensure!(
        args.seconds.is_finite() && args.seconds > 0.0,
        "--seconds {}: expected a finite duration > 0",
        args.seconds
    );
    let harness: [f32; 4] = args
        .harness
        .as_slice()
        .try_into()
        .map_err(|_| anyhow::anyhow!("--harness {:?}: expected four gains", args.harness))?;
    anyhow::ensure!(
        harness.iter().all(|g| g.is_finite() && *g >= 0.0),
        "--harness {harness:?}: expected four finite gains ≥ 0"
    );
    let cfg = sim_config(&args.sets)?;
    let control_dt = cfg.dt * cfg.decimation as f32;
    let steps = (args.seconds / control_dt).round().max(1.0) as usize;
    let skills = SkillConfig::read(&args.skill_config)?;
    let lib = MotionLib::from_skill_config(&skills, LibraryOptions::default())?;
    let assets = Assets::locate()?;
    let model = G1Model::load(&assets, &ModelOptions::default())?;
    let starts = starts(&model, &lib, &args.skill, args.phases, steps, control_dt)?;
    anyhow::ensure!(!starts.is_empty(), "--skill {}: the skill has no clips", args.skill);
    let (physhsi, clip_floor) = measure(&model, &cfg, harness, &starts)?;
    let mujoco =
        args.mujoco.as_deref().map(|python| mujoco(python, &assets, &cfg, harness, &starts)).transpose()?;
    Ok(ContactFidelity {
        skill: args.skill.clone(),
        settings: args.sets.clone(),
        harness,
        physhsi,
        clip_floor,
        mujoco,
    })
}

/// Runs the measure and prints the table (or JSON).
pub fn run(args: &ContactFidelityArgs) -> anyhow::Result<()> {
    let report = study(args)?;
    if args.json {
        say!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    let settings =
        if report.settings.is_empty() { "defaults".to_string() } else { report.settings.join(" ") };
    let [k, d, kr, dr] = report.harness;
    say!(
        "{} clips replayed open-loop, pelvis harness {k} N/m, {d} N·s/m, {kr} N·m/rad, {dr} N·m·s/rad; physics settings: {settings}",
        report.skill
    );
    say!(
        "| simulator | rollouts | fell | upright (s) | stance samples | slip m/s mean / median / p90 | yaw °/s mean / median / p90 | physics steps/s |"
    );
    say!("|---|---|---|---|---|---|---|---|");
    let row = |name: &str, s: &FootStats| -> anyhow::Result<()> {
        say!(
            "| {name} | {} | {} | {:.2} | {} | {:.3} / {:.3} / {:.3} | {:.1} / {:.1} / {:.1} | {:.0} |",
            s.rollouts,
            s.fell,
            s.upright_s_mean,
            s.stance_samples,
            s.slip_m_s[0],
            s.slip_m_s[1],
            s.slip_m_s[2],
            s.yaw_rate_deg_s[0],
            s.yaw_rate_deg_s[1],
            s.yaw_rate_deg_s[2],
            s.physics_steps_per_s
        );
        Ok(())
    };
    row("physhsi (rapier)", &report.physhsi)?;
    row("the clip's own feet over our stance steps", &report.clip_floor)?;
    if let Some(m) = &report.mujoco {
        row(&format!("MuJoCo {}", m.mujoco), &m.stats)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(x: f32, yaw: f32, force: f32) -> FootSample {
        FootSample { pos: Vec3::new(x, 0.0, 0.05), yaw, force }
    }

    /// 1 cm in 0.02 s is 0.5 m/s; a step with an unloaded end, or one the clip does not plant
    /// the foot over, is not stance; the heading change across ±π is the short way round.
    #[test]
    fn stance_steps_need_a_planted_clip_foot_and_load_at_both_ends_and_yaw_wraps() {
        let pi = std::f32::consts::PI;
        let track = [
            sample(0.00, pi - 0.01, 300.0),
            sample(0.01, -pi + 0.01, 300.0),
            sample(0.02, -pi + 0.01, 10.0),
            sample(0.50, 0.0, 300.0),
            sample(0.50, 0.0, 300.0),
            sample(0.60, 0.0, 300.0),
        ];
        let steps = stance_steps(&track, &[true, true, true, true, false]);
        assert_eq!(steps, vec![0, 3]);
        let (slip, yaw) = foot_motion(&track, &steps, 0.02);
        assert!((slip[0] - 0.5).abs() < 1e-4 && slip[1] == 0.0, "{slip:?}");
        assert!((yaw[0] - 1.0).abs() < 1e-3 && yaw[1] == 0.0, "{yaw:?}");
    }

    #[test]
    fn summary_is_mean_median_and_nearest_rank_p90() {
        let v: Vec<f32> = (1..=11).map(|i| i as f32).collect();
        assert_eq!(summary(v), [6.0, 6.0, 10.0]);
        assert_eq!(summary(Vec::new()), [0.0; 3]);
    }

    #[test]
    fn settings_are_physics_keys_only_and_are_validated() {
        let cfg =
            sim_config(&["sim.solver_iterations=4".into(), "sim.friction_in_bias_pass=true".into()]).unwrap();
        assert_eq!((cfg.solver_iterations, cfg.friction_in_bias_pass), (4, true));
        let e = sim_config(&["learn.seed=3".into()]).unwrap_err().to_string();
        assert!(e.contains("learn.seed=3") && e.contains("sim.KEY=VALUE"), "{e}");
        let e = sim_config(&["sim.dt=-1".into()]).unwrap_err().to_string();
        assert!(e.contains("sim.dt"), "{e}");
        assert!(sim_config(&["sim.no_such_key=1".into()]).is_err());
    }

    /// On ice the stance feet slide: with ground friction 0.05 the walking replays' slip is
    /// several times what the default ground gives (a measure that could not tell would fail).
    #[test]
    fn slippery_ground_makes_the_stance_feet_slide() {
        let Some(assets) = physhsi_assets::for_test("slippery_ground_makes_the_stance_feet_slide") else {
            return;
        };
        let skill_config = assets.skill_config("sitdown");
        let args = |sets: Vec<String>| ContactFidelityArgs {
            skill_config: skill_config.clone(),
            skill: "loco".into(),
            phases: 1,
            seconds: 1.0,
            harness: HARNESS.to_vec(),
            sets,
            mujoco: None,
            json: false,
        };
        let firm = study(&args(Vec::new())).unwrap().physhsi;
        // rapier averages the two colliders' coefficients: both go to 0.05.
        let ice = study(&args(vec!["sim.ground_friction=0.05".into(), "sim.default_friction=0.05".into()]))
            .unwrap()
            .physhsi;
        assert!(firm.stance_samples > 50 && ice.stance_samples > 50, "{firm:?} {ice:?}");
        assert!(
            ice.slip_m_s[0] > 3.0 * firm.slip_m_s[0],
            "ice {:?} vs firm {:?}",
            ice.slip_m_s,
            firm.slip_m_s
        );
    }
}
