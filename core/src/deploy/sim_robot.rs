//! The simulated robot the runtime rehearses against: our rapier G1 in the task's scene,
//! driven by motor commands as the G1's drivers take them, with a simulated gantry and
//! operator, and the task's own success and termination tests grading every episode.
//!
//! An episode: the robot hangs at the default pose from the gantry (pelvis fixed) while the
//! runtime damps and soft-starts; once the commands have held the default pose for
//! [`GANTRY_SETTLE_S`], the operator lowers the gantry and presses "start"; the episode then
//! runs until the task's termination, its success test on a time-out
//! (`TaskBuild::episode_length_s`), or a blow-up; the operator then presses "stop" and, once
//! the motors are damped, resets the scene for the next episode. The scene and start are the
//! task's evaluation scenes (as `physhsi run <task> --mode eval` draws them).
//!
//! [`LockStepLink`] connects it to the runtime in the same process, one control period of
//! physics per command (tests, fast rehearsals); `physhsi robot sim` serves it over DDS in real
//! time.

use super::config::{LocalizationSource, PerceptionConfig};
use super::robot::{
    CommandSink, Localization, LocalizedObject, MotorCommand, RemoteButtons, RobotLink, RobotReading,
    is_damping,
};
use super::sim_sensors::SimSensors;
use crate::env::{StepMemory, capture, remember};
use crate::task::{JointVec, NUM_JOINTS, Pose, Snapshot, TaskEnv};
use physhsi_math::{heading, wrap_angle};
use physhsi_sim::{DomainRandomization, Link, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Seconds the commands must hold the default pose before the simulated operator lowers the
/// gantry and presses start.
pub const GANTRY_SETTLE_S: f32 = 0.1;
/// Seconds of damping after an episode before the simulated operator resets the scene.
pub const RESET_AFTER_DAMPING_S: f32 = 0.2;

/// How one rehearsal episode ended, by the simulator's truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RehearsalEpisode {
    /// The task's success test on the final state (`None`: the task has none).
    pub success: Option<bool>,
    /// `time_out`, the task's termination reason, `blow_up`, or `damped` when the runtime
    /// stopped the policy first.
    pub reason: String,
    /// Seconds from the gantry's release to the end.
    pub duration_s: f32,
    /// How well the perception chain localized the objects, when it ran in the loop.
    pub perception: Option<PerceptionStats>,
}

/// The perception chain's accuracy over one rehearsal episode: the error of each tracked
/// object's position relative to the pelvis (what the policy observes), estimate against the
/// simulator's truth, over the control steps while the policy ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PerceptionStats {
    /// Mean error (m).
    pub mean_error_m: f32,
    /// Error at the episode's last control step (m).
    pub final_error_m: f32,
    /// Mean error of the object's heading relative to the pelvis's (degrees).
    pub mean_heading_error_deg: f32,
    /// Control steps at which an object was missing from the localization (masked, or no
    /// localization yet).
    pub missing_steps: u32,
    /// Camera frames fed to the node since the scene was reset, those rendered (a tag could be
    /// in view), and the tag detections in them.
    pub frames: u64,
    /// See `frames`.
    pub rendered: u64,
    /// See `frames`.
    pub detections: u64,
}

/// Faults a test injects into what the simulated robot reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Faults {
    /// Stop sending states after this much simulated time in the episode (a cable pulled).
    pub states_stop_after_s: Option<f32>,
    /// Stop sending localizations after this much time in the episode.
    pub localization_stops_after_s: Option<f32>,
    /// From this time on, report joint `.1` offset by `.2` rad.
    pub joint_offset: Option<(f32, usize, f32)>,
    /// From this time on, report joint `.1`'s velocity as `.2` rad/s.
    pub joint_velocity: Option<(f32, usize, f32)>,
    /// From this time on, report a NaN joint position.
    pub nan_state_after_s: Option<f32>,
    /// From this time on, report a NaN object position.
    pub nan_localization_after_s: Option<f32>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// Hanging; `held` s of default-pose commands so far.
    Gantry { held: f32 },
    /// Running since `steps` control steps.
    Running,
    /// Ended; `damped` s of damping seen since.
    Ended { damped: f32 },
}

/// The simulated robot.
pub struct SimRobot {
    world: World,
    task: Box<dyn TaskEnv>,
    randomization: DomainRandomization,
    rng: ChaCha8Rng,
    memory: StepMemory,
    q_default: JointVec,
    kp: JointVec,
    episode_steps: u32,
    decimation: usize,
    substep_s: f32,
    stage: Stage,
    steps: u32,
    substeps: usize,
    episode_time: f32,
    buttons: RemoteButtons,
    results: Vec<RehearsalEpisode>,
    faults: Faults,
    blow_ups: u64,
    sensors: Option<SimSensors>,
    tracked: Vec<String>,
    errors: ErrorSum,
    perception_failures: u64,
}

/// Running sums of the localization error over an episode.
#[derive(Debug, Clone, Copy, Default)]
struct ErrorSum {
    sum: f64,
    heading_sum: f64,
    n: u32,
    last: f32,
    missing: u32,
}

impl SimRobot {
    /// A simulated robot around `world`, whose scene `task` builds and resets, with episodes of
    /// `episode_steps` control steps; `q_default` and `kp` are the runtime's (to see when it
    /// holds the default pose); `perception` says where its localization comes from.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        mut world: World,
        mut task: Box<dyn TaskEnv>,
        randomization: DomainRandomization,
        q_default: JointVec,
        kp: JointVec,
        episode_steps: u32,
        perception: &PerceptionConfig,
        seed: u64,
    ) -> anyhow::Result<Self> {
        task.build_scene(&mut world)?;
        let tracked = task.observed_objects().into_iter().map(|(name, _)| name.to_string()).collect();
        let sensors = match perception.source {
            LocalizationSource::Truth => None,
            LocalizationSource::Camera => Some(SimSensors::new(perception, seed.wrapping_add(1))?),
        };
        let cfg = world.config().clone();
        let memory = StepMemory::at_reset(&world);
        let mut robot = Self {
            world,
            task,
            randomization,
            rng: ChaCha8Rng::seed_from_u64(seed),
            memory,
            q_default,
            kp,
            episode_steps,
            decimation: cfg.decimation,
            substep_s: cfg.dt,
            stage: Stage::Gantry { held: 0.0 },
            steps: 0,
            substeps: 0,
            episode_time: 0.0,
            buttons: RemoteButtons::default(),
            results: Vec::new(),
            faults: Faults::default(),
            blow_ups: 0,
            sensors,
            tracked,
            errors: ErrorSum::default(),
            perception_failures: 0,
        };
        robot.reset()?;
        Ok(robot)
    }

    /// Physics substeps per control step.
    pub fn decimation(&self) -> usize {
        self.decimation
    }

    /// Seconds per physics substep.
    pub fn substep_s(&self) -> f32 {
        self.substep_s
    }

    /// Injects faults from now on.
    pub fn set_faults(&mut self, faults: Faults) {
        self.faults = faults;
    }

    /// The episodes graded so far.
    pub fn results(&self) -> &[RehearsalEpisode] {
        &self.results
    }

    /// Whether the last episode ended and the controller has answered the operator's stop by
    /// damping the motors (so a server may go away without leaving the controller waiting on
    /// a state that never comes).
    pub fn stop_acknowledged(&self) -> bool {
        matches!(self.stage, Stage::Ended { damped } if damped > 0.0)
    }

    /// A new scene and start (the task's reset), the robot hanging from the gantry. A world
    /// that blew up is rebuilt first.
    pub fn reset(&mut self) -> anyhow::Result<()> {
        self.world.reset_to_default();
        self.task.reset(&mut self.world, &mut self.rng)?;
        let params = self.randomization.sample(self.world.model(), &mut self.rng);
        self.world.set_episode_params(&params)?;
        self.world.reset_delay_buffer();
        self.world.set_root_fixed(true);
        self.memory = StepMemory::at_reset(&self.world);
        self.stage = Stage::Gantry { held: 0.0 };
        self.steps = 0;
        self.substeps = 0;
        self.episode_time = 0.0;
        self.buttons = RemoteButtons::default();
        self.errors = ErrorSum::default();
        if let Some(sensors) = self.sensors.as_mut() {
            let s = capture(&self.world, &self.memory, 0);
            sensors.start(&self.world, &s, &self.tracked)?;
        }
        Ok(())
    }

    /// Writes the perception inputs of the episode under way and of every following one to
    /// sensor logs in `dir` ([`SimSensors::record_inputs`]).
    pub fn record_perception_inputs(&mut self, dir: &std::path::Path) -> anyhow::Result<()> {
        match self.sensors.as_mut() {
            Some(sensors) => sensors.record_inputs(dir.to_path_buf()),
            None => anyhow::bail!(
                "recording perception inputs needs deploy.perception.source = \"camera\" (the truth has none)"
            ),
        }
    }

    /// Closes the current episode's sensor log, if one is being written.
    pub fn finish_perception_log(&mut self) -> anyhow::Result<()> {
        self.sensors.as_mut().map_or(Ok(()), SimSensors::finish_recording)
    }

    /// Localizations the perception chain failed to produce (each logged; the runtime sees
    /// no localization then).
    pub fn perception_failures(&self) -> u64 {
        self.perception_failures
    }

    fn holds_default(&self, cmd: &MotorCommand) -> bool {
        (0..NUM_JOINTS)
            .all(|j| (cmd.q[j] - self.q_default[j]).abs() < 1e-4 && (cmd.kp[j] - self.kp[j]).abs() < 1e-3)
    }

    /// Advances the simulation by `n` physics substeps under `cmd`, running the gantry, the
    /// episode and the simulated operator.
    pub fn advance(&mut self, cmd: &MotorCommand, n: usize) -> anyhow::Result<()> {
        let dt = self.substep_s * n as f32;
        match self.stage {
            Stage::Gantry { held } => {
                let held = if self.holds_default(cmd) { held + dt } else { 0.0 };
                if held >= GANTRY_SETTLE_S {
                    self.world.set_root_fixed(false);
                    self.buttons.start = true;
                    self.stage = Stage::Running;
                } else {
                    self.stage = Stage::Gantry { held };
                }
                self.step_physics(cmd, n)?;
            }
            Stage::Running => {
                if is_damping(cmd) {
                    // The runtime stopped the policy (a safety trigger or its operator).
                    self.finish("damped".into(), None);
                } else if !self.holds_default(cmd) {
                    // The policy runs: the operator lets go of start.
                    self.buttons.start = false;
                }
                self.step_physics(cmd, n)?;
                if self.stage == Stage::Running {
                    self.episode_time += dt;
                    self.substeps += n;
                    while self.substeps >= self.decimation {
                        self.substeps -= self.decimation;
                        self.control_step();
                        if self.stage != Stage::Running {
                            break;
                        }
                    }
                }
            }
            Stage::Ended { damped } => {
                let damped = if is_damping(cmd) { damped + dt } else { 0.0 };
                self.stage = Stage::Ended { damped };
                self.step_physics(cmd, n)?;
                if damped >= RESET_AFTER_DAMPING_S && matches!(self.stage, Stage::Ended { .. }) {
                    self.reset()?;
                }
            }
        }
        Ok(())
    }

    /// Steps the physics; a blow-up ends a running episode, and outside an episode (the
    /// robot limp after one, or on the gantry) resets the scene at once.
    fn step_physics(&mut self, cmd: &MotorCommand, n: usize) -> anyhow::Result<()> {
        if self.world.step_motors(cmd, n).is_ok() {
            if let Some(sensors) = self.sensors.as_mut() {
                let pose = |link| {
                    let (pos, rot) = self.world.link_pose(link);
                    Pose::new(pos, rot)
                };
                sensors.step((self.substep_s * n as f32) as f64, &pose(Link::Pelvis), &pose(Link::Torso))?;
            }
            return Ok(());
        }
        self.blow_ups += 1;
        if self.stage == Stage::Running {
            self.finish(crate::env::BLOW_UP.into(), None);
            Ok(())
        } else {
            self.reset()
        }
    }

    /// Physics blow-ups so far (each ended its episode or reset the scene).
    pub fn blow_ups(&self) -> u64 {
        self.blow_ups
    }

    fn snapshot(&self) -> Snapshot {
        let mut s = capture(&self.world, &self.memory, self.steps);
        s.stage = self.task.stage();
        s.task_state = self.task.task_state();
        s
    }

    fn control_step(&mut self) {
        self.steps += 1;
        let mut s = self.snapshot();
        self.task.advance(&s);
        s.stage = self.task.stage();
        s.task_state = self.task.task_state();
        remember(&mut self.memory, &self.world, &s);
        self.score_localization(&s);
        if let Some(reason) = self.task.termination(&s) {
            self.finish(reason.to_string(), Some(&s));
        } else if self.steps >= self.episode_steps {
            self.finish(crate::env::TIME_OUT.into(), Some(&s));
        }
    }

    /// Adds this control step's localization error of every tracked object (relative to the
    /// pelvis, estimate against truth) to the episode's sums.
    fn score_localization(&mut self, s: &Snapshot) {
        let Some(sensors) = self.sensors.as_mut() else { return };
        let loc = sensors.localization(Duration::ZERO).ok().flatten();
        for name in &self.tracked {
            let (Some(truth), Some(est)) = (
                s.object(name),
                loc.as_ref().and_then(|l| Some((l, l.objects.iter().find(|o| &o.name == name)?))),
            ) else {
                self.errors.missing += 1;
                continue;
            };
            let (l, o) = est;
            let estimated = l.pelvis.rot.inverse_transform_vector(&(o.pose.pos - l.pelvis.pos));
            let true_rel = s.base.rot.inverse_transform_vector(&(truth.pose.pos - s.base.pos));
            let e = (estimated - true_rel).norm();
            let dyaw = (heading(&o.pose.rot) - heading(&l.pelvis.rot))
                - (heading(&truth.pose.rot) - heading(&s.base.rot));
            self.errors.heading_sum += wrap_angle(dyaw).abs().to_degrees() as f64;
            self.errors.sum += e as f64;
            self.errors.n += 1;
            self.errors.last = e;
        }
    }

    fn perception_stats(&self) -> Option<PerceptionStats> {
        let sensors = self.sensors.as_ref()?;
        let (frames, rendered, detections) = sensors.counts();
        let e = self.errors;
        Some(PerceptionStats {
            mean_error_m: if e.n > 0 { (e.sum / e.n as f64) as f32 } else { f32::NAN },
            final_error_m: if e.n > 0 { e.last } else { f32::NAN },
            mean_heading_error_deg: if e.n > 0 { (e.heading_sum / e.n as f64) as f32 } else { f32::NAN },
            missing_steps: e.missing,
            frames,
            rendered,
            detections,
        })
    }

    fn finish(&mut self, reason: String, s: Option<&Snapshot>) {
        let success = s.and_then(|s| self.task.success(s));
        tracing::info!(reason = %reason, success = ?success, seconds = self.episode_time, "rehearsal episode ended");
        let perception = self.perception_stats();
        self.results.push(RehearsalEpisode { success, reason, duration_s: self.episode_time, perception });
        self.stage = Stage::Ended { damped: 0.0 };
        self.buttons = RemoteButtons { stop: true, start: false };
    }

    fn after(&self, at: Option<f32>) -> bool {
        at.is_some_and(|t| self.stage == Stage::Running && self.episode_time >= t)
    }

    /// The robot's state as its low-level interface reports it, received at `received`; `None`
    /// while a fault withholds it.
    pub fn reading(&self, received: Duration) -> Option<RobotReading> {
        if self.after(self.faults.states_stop_after_s) {
            return None;
        }
        let r = self.world.robot();
        let mut q = r.q;
        let mut qd = r.qd;
        if let Some((t, j, dq)) = self.faults.joint_offset
            && self.after(Some(t))
        {
            q[j] += dq;
        }
        if let Some((t, j, v)) = self.faults.joint_velocity
            && self.after(Some(t))
        {
            qd[j] = v;
        }
        if self.after(self.faults.nan_state_after_s) {
            q[0] = f32::NAN;
        }
        Some(RobotReading {
            received,
            q,
            qd,
            tau_est: r.tau,
            imu_rot: r.root_rot,
            gyro: r.ang_vel_base,
            buttons: self.buttons,
        })
    }

    /// The localization, received at `received`: the perception chain's (`deploy.perception`
    /// `source = "camera"`), or the simulator's truth in the world frame (as odometry without
    /// drift would give it); `None` while a fault withholds it, before the first odometry
    /// sample, or when the chain fails (logged and counted).
    pub fn localization(&mut self, received: Duration) -> Option<Localization> {
        if self.after(self.faults.localization_stops_after_s) {
            return None;
        }
        let mut loc = match self.sensors.as_mut() {
            Some(sensors) => match sensors.localization(received) {
                Ok(loc) => loc?,
                Err(e) => {
                    self.perception_failures += 1;
                    tracing::error!(error = %e, "the simulated robot's perception chain failed");
                    return None;
                }
            },
            None => self.true_localization(received),
        };
        if self.after(self.faults.nan_localization_after_s) {
            for o in &mut loc.objects {
                o.pose.pos.x = f32::NAN;
            }
        }
        Some(loc)
    }

    fn true_localization(&self, received: Duration) -> Localization {
        let s = self.snapshot();
        let objects = s
            .objects
            .iter()
            .filter(|o| o.enabled)
            .map(|o| LocalizedObject {
                name: o.name.clone(),
                pose: o.pose,
                half_extents: o.half_extents,
                estimate: None,
            })
            .collect();
        Localization { received, pelvis: Pose::new(s.base.pos, s.base.rot), objects }
    }
}

/// The simulated robot in the runtime's process: each command steps one control period of
/// physics, and the state it reaches is received at the end of that period.
pub struct LockStepLink {
    shared: Arc<LockStep>,
}

struct LockStep {
    robot: Mutex<SimRobot>,
    clock: Arc<dyn super::clock::Clock>,
    newest: Mutex<(Option<RobotReading>, Option<Localization>)>,
}

impl LockStepLink {
    /// Connects `robot`, stamping states with `clock`.
    pub fn new(mut robot: SimRobot, clock: Arc<dyn super::clock::Clock>) -> Self {
        let now = clock.now();
        let newest = (robot.reading(now), robot.localization(now));
        Self { shared: Arc::new(LockStep { robot: Mutex::new(robot), clock, newest: Mutex::new(newest) }) }
    }

    /// Runs `f` on the simulated robot.
    pub fn with_robot<T>(&self, f: impl FnOnce(&mut SimRobot) -> T) -> anyhow::Result<T> {
        self.handle().with_robot(f)
    }

    /// A handle on the simulated robot that outlives borrows of the link.
    pub fn handle(&self) -> SimRobotHandle {
        SimRobotHandle(self.shared.clone())
    }
}

/// Access to a [`LockStepLink`]'s simulated robot.
#[derive(Clone)]
pub struct SimRobotHandle(Arc<LockStep>);

impl SimRobotHandle {
    /// Runs `f` on the simulated robot.
    pub fn with_robot<T>(&self, f: impl FnOnce(&mut SimRobot) -> T) -> anyhow::Result<T> {
        let mut r =
            self.0.robot.lock().map_err(|_| anyhow::anyhow!("the simulated robot's lock is poisoned"))?;
        Ok(f(&mut r))
    }
}

impl CommandSink for LockStep {
    fn send(&self, cmd: &MotorCommand) -> anyhow::Result<()> {
        let mut robot =
            self.robot.lock().map_err(|_| anyhow::anyhow!("the simulated robot's lock is poisoned"))?;
        let n = robot.decimation();
        robot.advance(cmd, n)?;
        let at = self.clock.now() + Duration::from_secs_f32(robot.substep_s() * n as f32);
        let fresh = (robot.reading(at), robot.localization(at));
        drop(robot);
        let mut newest = self.newest.lock().map_err(|_| anyhow::anyhow!("lock poisoned"))?;
        *newest = fresh;
        Ok(())
    }
}

impl RobotLink for LockStepLink {
    fn latest_state(&mut self) -> Option<RobotReading> {
        self.shared.newest.lock().ok()?.0.take()
    }

    fn latest_localization(&mut self) -> Option<Localization> {
        self.shared.newest.lock().ok()?.1.take()
    }

    fn commands(&self) -> Arc<dyn CommandSink> {
        self.shared.clone()
    }
}
