//! The control loop: damping, a soft start to the default pose, then the policy at 50 Hz on a
//! monotonic clock, with every safety trigger checked each tick and a watchdog beside it.
//!
//! Per tick: read the newest state and localization → check the triggers → per phase, the
//! command (damping; the soft-start interpolation; the default pose; the policy's PD targets
//! q_default + action_scale · a with the task's kp/kd) → send → log. A trigger switches to
//! damping on the tick it is seen and ends the episode after `deploy.damping_s` of damping.

use super::clock::Clock;
use super::config::DeployConfig;
use super::input::DeployInput;
use super::record::{DeployLog, TickRecord};
use super::robot::{Localization, MotorCommand, RobotLink, RobotReading, damping, position_command};
use super::safety::{SafetyLimits, Trigger, check_finite};
use super::timing::TickTimer;
use super::watchdog::Watchdog;
use crate::task::{JointVec, NUM_JOINTS};
use physhsi_learn::inference::InferencePolicy;
use physhsi_learn::linalg::Matrix;
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// A policy the runtime can run: actor input in, one action per joint out.
pub trait Actor: Send {
    /// The action for one actor input.
    fn act(&mut self, obs: &[f32]) -> anyhow::Result<Vec<f32>>;
}

impl Actor for InferencePolicy {
    fn act(&mut self, obs: &[f32]) -> anyhow::Result<Vec<f32>> {
        let m = Matrix { rows: 1, cols: obs.len(), data: obs.to_vec() };
        Ok(InferencePolicy::act(self, &m)?.data)
    }
}

/// How actions become PD targets: the task's gains, default pose and action scale.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionMapping {
    /// Position gains (N·m/rad).
    pub kp: JointVec,
    /// Velocity gains.
    pub kd: JointVec,
    /// The pose of a zero action.
    pub q_default: JointVec,
    /// Target offset per action unit (rad), `sim.action_scale` (0.25).
    pub action_scale: f32,
}

impl ActionMapping {
    /// The PD targets of `action`.
    pub fn targets(&self, action: &JointVec) -> JointVec {
        std::array::from_fn(|j| self.q_default[j] + self.action_scale * action[j])
    }
}

/// Where the runtime is in its start-up sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// No state has arrived yet: damping is sent.
    WaitingForState,
    /// Damping mode after the first state.
    Damping,
    /// Moving the PD target to the default pose.
    SoftStart,
    /// Holding the default pose.
    Hold,
    /// The policy runs.
    Policy,
    /// A trigger fired: damping until the episode ends.
    Stopped,
}

/// How one deploy episode went.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeployEpisode {
    /// What stopped it (`None`: it ended by `deploy.max_policy_s`).
    pub trigger: Option<Trigger>,
    /// The phase the trigger fired in.
    pub stopped_in: Phase,
    /// Ticks the policy ran.
    pub policy_ticks: u64,
}

/// The runtime for one policy on one robot.
pub struct DeployRuntime {
    cfg: DeployConfig,
    input: DeployInput,
    actor: Box<dyn Actor>,
    mapping: ActionMapping,
    limits: SafetyLimits,
    observes_objects: bool,
}

/// Longest wait for the robot's first state before the runtime gives up.
const FIRST_STATE_TIMEOUT: Duration = Duration::from_secs(10);

impl DeployRuntime {
    /// A runtime for `actor` whose input `input` builds; `limits.cfg` must be `cfg.safety`.
    pub fn new(
        cfg: DeployConfig,
        mut input: DeployInput,
        actor: Box<dyn Actor>,
        mapping: ActionMapping,
        limits: SafetyLimits,
    ) -> anyhow::Result<Self> {
        cfg.validate()?;
        let observes_objects = input.observes_objects();
        Ok(Self { cfg, input, actor, mapping, limits, observes_objects })
    }

    fn damping(&self) -> MotorCommand {
        damping(self.cfg.damping_kd)
    }

    /// Runs one episode on `link`: from damping through the soft start to the policy, until a
    /// trigger (or `deploy.max_policy_s`) ends it. `stop` is the operator's stop (Ctrl-C, a
    /// key); `log` receives every tick, `timer` its timing. An error only for a robot that
    /// never sends a state or a command that cannot be sent.
    pub fn run_episode(
        &mut self,
        link: &mut dyn RobotLink,
        clock: Arc<dyn Clock>,
        stop: &AtomicBool,
        log: &mut dyn DeployLog,
        timer: &mut TickTimer,
    ) -> anyhow::Result<DeployEpisode> {
        let period = Duration::from_secs_f64(self.cfg.period_s());
        let sink = link.commands();
        let watchdog = Watchdog::start(
            clock.clone(),
            sink.clone(),
            self.damping(),
            Duration::from_secs_f32(self.cfg.safety.watchdog_ms / 1e3),
        )?;
        let (mut phase, mut phase_since) = (Phase::WaitingForState, clock.now());
        let (mut reading, mut loc): (Option<RobotReading>, Option<Localization>) = (None, None);
        let mut soft_from: JointVec = [0.0; NUM_JOINTS];
        let mut trigger: Option<Trigger> = None;
        let mut stopped_in = Phase::WaitingForState;
        let mut policy_ticks = 0u64;
        let start = clock.now();
        let mut tick = 0u64;
        loop {
            let deadline = start + period * tick as u32;
            tick += 1;
            clock.sleep_until(deadline);
            let now = clock.now();
            let work_start = std::time::Instant::now();
            watchdog.beat(now);
            if let Some(r) = link.latest_state() {
                reading = Some(r);
            }
            if let Some(l) = link.latest_localization() {
                loc = Some(l);
            }
            let since = now.saturating_sub(phase_since).as_secs_f32();
            // The triggers, in every phase once a state has arrived.
            let mut fired = None;
            if phase != Phase::Stopped {
                if watchdog.fired() {
                    fired = Some(Trigger::Watchdog);
                } else if stop.load(Ordering::Acquire) || reading.as_ref().is_some_and(|r| r.buttons.stop) {
                    fired = Some(Trigger::OperatorStop);
                } else if phase != Phase::WaitingForState {
                    fired = self.limits.check_state(reading.as_ref(), now);
                    if fired.is_none() && phase == Phase::Policy && self.observes_objects {
                        fired = self.limits.check_localization(loc.as_ref().map(|l| l.received), now);
                    }
                }
            }
            let mut action: Option<JointVec> = None;
            let mut cmd = self.damping();
            if fired.is_none() {
                match phase {
                    Phase::WaitingForState => {
                        if let Some(r) = &reading {
                            anyhow::ensure!(
                                now.saturating_sub(r.received) < Duration::from_secs(1),
                                "the robot's newest state is {:.1} s old",
                                now.saturating_sub(r.received).as_secs_f32()
                            );
                            (phase, phase_since) = (Phase::Damping, now);
                        } else {
                            anyhow::ensure!(
                                now.saturating_sub(start) < FIRST_STATE_TIMEOUT,
                                "no state from the robot in {} s (is it on, and on this DDS domain and interface?)",
                                FIRST_STATE_TIMEOUT.as_secs()
                            );
                        }
                    }
                    Phase::Damping => {
                        if since >= self.cfg.damping_s
                            && let Some(r) = &reading
                        {
                            soft_from = r.q;
                            (phase, phase_since) = (Phase::SoftStart, now);
                        }
                    }
                    Phase::SoftStart | Phase::Hold | Phase::Policy | Phase::Stopped => {}
                }
                match phase {
                    Phase::SoftStart => {
                        let f = if self.cfg.soft_start_s > 0.0 {
                            (now.saturating_sub(phase_since).as_secs_f32() / self.cfg.soft_start_s).min(1.0)
                        } else {
                            1.0
                        };
                        let q: JointVec = std::array::from_fn(|j| {
                            soft_from[j] + f * (self.mapping.q_default[j] - soft_from[j])
                        });
                        cmd = position_command(&q, &self.mapping.kp, &self.mapping.kd);
                        if f >= 1.0 {
                            (phase, phase_since) = (Phase::Hold, now);
                        }
                    }
                    Phase::Hold => {
                        cmd = position_command(&self.mapping.q_default, &self.mapping.kp, &self.mapping.kd);
                    }
                    _ => {}
                }
                let started = !self.cfg.wait_for_start || reading.as_ref().is_some_and(|r| r.buttons.start);
                if phase == Phase::Hold
                    && started
                    && now.saturating_sub(phase_since).as_secs_f32() >= self.cfg.hold_s
                {
                    self.input.reset();
                    (phase, phase_since) = (Phase::Policy, now);
                }
                let limit = self.cfg.max_policy_s;
                if phase == Phase::Policy
                    && limit > 0.0
                    && now.saturating_sub(phase_since).as_secs_f32() >= limit
                {
                    stopped_in = Phase::Policy;
                    (phase, phase_since) = (Phase::Stopped, now);
                }
                if phase == Phase::Policy {
                    let Some(r) = reading.as_ref() else {
                        anyhow::bail!("the policy phase began without a robot state");
                    };
                    let obs = self.input.observe(r, loc.as_ref());
                    fired = check_finite(&obs, "observation");
                    if fired.is_none() {
                        let a = self.actor.act(&obs)?;
                        anyhow::ensure!(
                            a.len() == NUM_JOINTS,
                            "the policy gave {} actions, expected {NUM_JOINTS}",
                            a.len()
                        );
                        fired = check_finite(&a, "action");
                        if fired.is_none() {
                            let a: JointVec = std::array::from_fn(|j| a[j]);
                            self.input.acted(&a);
                            cmd = position_command(
                                &self.mapping.targets(&a),
                                &self.mapping.kp,
                                &self.mapping.kd,
                            );
                            action = Some(a);
                            policy_ticks += 1;
                        }
                    }
                }
            }
            if let Some(t) = &fired {
                tracing::warn!(trigger = t.name(), phase = ?phase, "safety trigger: damping");
                log.safety(now, phase, t)?;
                cmd = self.damping();
                action = None;
                stopped_in = phase;
                trigger = Some(t.clone());
                (phase, phase_since) = (Phase::Stopped, now);
            }
            if phase == Phase::Stopped {
                cmd = self.damping();
            }
            sink.send(&cmd)?;
            let work = work_start.elapsed();
            timer.record(now.saturating_sub(deadline), work, period);
            log.tick(&TickRecord {
                time: now,
                phase,
                reading: reading.as_ref(),
                localization: loc.as_ref(),
                action: action.as_ref(),
                command: &cmd,
                work,
            })?;
            if phase == Phase::Stopped && now.saturating_sub(phase_since).as_secs_f32() >= self.cfg.damping_s
            {
                break;
            }
        }
        Ok(DeployEpisode { trigger, stopped_in, policy_ticks })
    }
}
