//! Issue 17 item 4: every safety trigger of the deploy runtime, against the simulated robot
//! (sit_down's in-distribution scene, lock-step, no DDS): the runtime starts in damping, soft
//! starts to the default pose, runs the policy, and on each trigger sends damping on the very
//! tick it sees it. Plus the start-up sequence itself.

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::deploy::clock::{Clock, MonotonicClock, SteppedClock};
use physhsi_core::deploy::record::{DeployLog, TickRecord};
use physhsi_core::deploy::robot::{
    CommandSink, Localization, MotorCommand, RobotLink, RobotReading, is_damping,
};
use physhsi_core::deploy::safety::Trigger;
use physhsi_core::deploy::sim_robot::{Faults, LockStepLink};
use physhsi_core::deploy::timing::TickTimer;
use physhsi_core::deploy::{Actor, DeployEpisode, Phase};
use physhsi_core::run::RunSettings;
use physhsi_core::run::deploy::DeployKit;
use physhsi_core::task::{NUM_JOINTS, SceneSet, Task};
use physhsi_task_sit_down::SitDown;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const PERIOD_S: f32 = 0.02;

fn settings(extra: &[&str]) -> RunSettings {
    let mut sets: Vec<String> = SitDown.evaluation_overrides(SceneSet::InDistribution);
    sets.extend(["deploy.damping_s=0.1", "deploy.soft_start_s=0.3"].iter().map(|s| s.to_string()));
    sets.extend(extra.iter().map(|s| s.to_string()));
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    RunSettings::build(&SitDown, Profile::Paper, None, &sets).unwrap()
}

/// Zero actions (the default pose) until call `nan_at` (NaN from then on), sleeping `stall`
/// on call `stall_at`, raising `stop` on call `stop_at`.
#[derive(Default)]
struct Scripted {
    calls: Arc<AtomicUsize>,
    nan_at: Option<usize>,
    stall_at: Option<(usize, Duration)>,
    stop_at: Option<(usize, Arc<AtomicBool>)>,
}

impl Actor for Scripted {
    fn act(&mut self, _obs: &[f32]) -> anyhow::Result<Vec<f32>> {
        let k = self.calls.fetch_add(1, Ordering::SeqCst);
        if let Some((at, d)) = self.stall_at
            && k == at
        {
            std::thread::sleep(d);
        }
        if let Some((at, flag)) = &self.stop_at
            && k == *at
        {
            flag.store(true, Ordering::SeqCst);
        }
        let v = if self.nan_at.is_some_and(|at| k >= at) { f32::NAN } else { 0.0 };
        Ok(vec![v; NUM_JOINTS])
    }
}

/// Every tick's phase and whether it sent damping, and the safety events.
#[derive(Default)]
struct Ticks {
    ticks: Vec<(Duration, Phase, bool)>,
    events: Vec<(Duration, String)>,
}

impl DeployLog for Ticks {
    fn tick(&mut self, t: &TickRecord<'_>) -> anyhow::Result<()> {
        self.ticks.push((t.time, t.phase, is_damping(t.command)));
        Ok(())
    }
    fn safety(&mut self, time: Duration, _: Phase, trigger: &Trigger) -> anyhow::Result<()> {
        self.events.push((time, trigger.name().to_string()));
        Ok(())
    }
}

impl Ticks {
    /// Time of the first policy tick.
    fn policy_start(&self) -> Duration {
        self.ticks.iter().find(|t| t.1 == Phase::Policy).expect("the policy never ran").0
    }

    /// The tick that stopped the policy: it must have sent damping, the tick before it not.
    fn stop_tick(&self) -> Duration {
        let k = self.ticks.iter().position(|t| t.1 == Phase::Stopped).expect("nothing stopped the policy");
        assert!(self.ticks[k].2, "the tick that saw the trigger did not send damping");
        assert!(
            !self.ticks[k - 1].2,
            "the tick before the trigger was already damping: {:?}",
            &self.ticks[k - 1]
        );
        assert!(self.ticks[k..].iter().all(|t| t.2), "a command after the trigger was not damping");
        self.ticks[k].0
    }
}

/// Sends through `inner`, noting when and whether each command was damping.
struct NotingSink {
    inner: Arc<dyn CommandSink>,
    sent: Mutex<Vec<(Instant, bool)>>,
}

impl CommandSink for NotingSink {
    fn send(&self, cmd: &MotorCommand) -> anyhow::Result<()> {
        self.sent.lock().unwrap().push((Instant::now(), is_damping(cmd)));
        self.inner.send(cmd)
    }
}

struct NotingLink {
    inner: LockStepLink,
    sink: Arc<NotingSink>,
}

impl RobotLink for NotingLink {
    fn latest_state(&mut self) -> Option<RobotReading> {
        self.inner.latest_state()
    }
    fn latest_localization(&mut self) -> Option<Localization> {
        self.inner.latest_localization()
    }
    fn commands(&self) -> Arc<dyn CommandSink> {
        self.sink.clone()
    }
}

/// Runs one episode against the lock-step simulated robot with `faults`.
fn episode(
    extra: &[&str],
    faults: Faults,
    actor: Scripted,
    stop: &AtomicBool,
    clock: Arc<dyn Clock>,
) -> Option<(DeployEpisode, Ticks, Arc<NotingSink>)> {
    let assets = physhsi_assets::for_test("deploy_safety")?;
    let mut kit = DeployKit::new(&SitDown, &settings(extra), &assets).unwrap();
    let mut robot = kit.sim_robot(7).unwrap();
    robot.set_faults(faults);
    let mut runtime = kit.runtime(Box::new(actor), None).unwrap();
    let inner = LockStepLink::new(robot, clock.clone());
    let sink = Arc::new(NotingSink { inner: inner.commands(), sent: Mutex::new(Vec::new()) });
    let mut link = NotingLink { inner, sink: sink.clone() };
    let mut log = Ticks::default();
    let ep = runtime.run_episode(&mut link, clock, stop, &mut log, &mut TickTimer::default()).unwrap();
    Some((ep, log, sink))
}

fn stepped() -> Arc<dyn Clock> {
    Arc::new(SteppedClock::default())
}

/// Runs `faults` and checks that `want` fired within `[from, to]` s of the policy's start,
/// with damping on its tick.
fn fires(extra: &[&str], faults: Faults, actor: Scripted, want: &str, from: f32, to: f32) -> Option<Trigger> {
    let (ep, log, _) = episode(extra, faults, actor, &AtomicBool::new(false), stepped())?;
    let trigger = ep.trigger.clone().expect("no trigger fired");
    assert_eq!(trigger.name(), want, "{trigger:?}");
    assert_eq!(ep.stopped_in, Phase::Policy);
    let after = log.stop_tick().saturating_sub(log.policy_start()).as_secs_f32();
    assert!(
        (from..=to).contains(&after),
        "{want} fired {after:.3} s after the policy started, expected {from}–{to}"
    );
    assert_eq!(log.events.len(), 1);
    Some(trigger)
}

#[test]
fn the_start_up_runs_damping_then_a_soft_start_then_the_policy() {
    let stop = AtomicBool::new(false);
    let Some((ep, log, _)) =
        episode(&["deploy.max_policy_s=0.2"], Faults::default(), Scripted::default(), &stop, stepped())
    else {
        return;
    };
    assert_eq!(ep.trigger, None, "{ep:?}");
    assert_eq!(ep.policy_ticks, 10);
    let phases: Vec<Phase> = log.ticks.iter().map(|t| t.1).collect();
    let first = |p: Phase| phases.iter().position(|&x| x == p).unwrap();
    // Damping first (0.1 s = 5 ticks after the first state), then the soft start, the hold
    // until the simulated operator presses start, the policy.
    assert!(first(Phase::Damping) < first(Phase::SoftStart));
    assert!(first(Phase::SoftStart) < first(Phase::Hold) && first(Phase::Hold) < first(Phase::Policy));
    assert!(
        log.ticks[..first(Phase::SoftStart)].iter().all(|t| t.2),
        "a command before the soft start was not damping"
    );
    let soft = phases.iter().filter(|&&p| p == Phase::SoftStart).count();
    assert!((14..=16).contains(&soft), "{soft} soft-start ticks for 0.3 s");
    assert!(log.ticks[first(Phase::SoftStart)..].iter().take_while(|t| t.1 != Phase::Stopped).all(|t| !t.2));
}

#[test]
fn a_stale_state_damps_on_the_tick_it_is_seen() {
    // States arrive at the end of each 20-ms period; the last one is older than the 50-ms
    // limit on the third tick after it.
    let faults = Faults { states_stop_after_s: Some(0.2), ..Faults::default() };
    if let Some(Trigger::StaleState { age_ms }) =
        fires(&[], faults, Scripted::default(), "stale_state", 0.2, 0.3)
    {
        assert!(age_ms > 50.0 && age_ms <= 70.0 + 1e-3, "{age_ms}");
    }
}

#[test]
fn a_nan_state_damps() {
    let faults = Faults { nan_state_after_s: Some(0.2), ..Faults::default() };
    let t = fires(&[], faults, Scripted::default(), "non_finite", 0.18, 0.26);
    assert!(t.is_none_or(|t| t == Trigger::NonFinite { what: "state" }));
}

#[test]
fn a_nan_observation_damps() {
    let faults = Faults { nan_localization_after_s: Some(0.2), ..Faults::default() };
    let t = fires(&[], faults, Scripted::default(), "non_finite", 0.18, 0.26);
    assert!(t.is_none_or(|t| t == Trigger::NonFinite { what: "observation" }));
}

#[test]
fn a_nan_action_damps() {
    let actor = Scripted { nan_at: Some(10), ..Scripted::default() };
    let t =
        fires(&[], Faults::default(), actor, "non_finite", 10.0 * PERIOD_S - 1e-4, 10.0 * PERIOD_S + 1e-4);
    assert!(t.is_none_or(|t| t == Trigger::NonFinite { what: "action" }));
}

#[test]
fn a_joint_past_its_limit_damps() {
    let faults = Faults { joint_offset: Some((0.2, 3, 5.0)), ..Faults::default() };
    let t = fires(&[], faults, Scripted::default(), "joint_position", 0.18, 0.26);
    assert!(t.is_none_or(|t| matches!(t, Trigger::JointPosition { joint: "left_knee_joint", .. })));
}

#[test]
fn a_joint_too_fast_damps() {
    let faults = Faults { joint_velocity: Some((0.2, 0, 100.0)), ..Faults::default() };
    let t = fires(&[], faults, Scripted::default(), "joint_velocity", 0.18, 0.26);
    assert!(t.is_none_or(|t| matches!(t, Trigger::JointVelocity { joint: "left_hip_pitch_joint", .. })));
}

#[test]
fn a_tilted_base_damps() {
    // Zero actions hold the default pose, from which the G1 pitches over within a second.
    let t =
        fires(&["deploy.safety.max_tilt_rad=0.3"], Faults::default(), Scripted::default(), "tilt", 0.1, 2.0);
    assert!(t.is_none_or(|t| matches!(t, Trigger::Tilt { angle } if angle > 0.3)));
}

#[test]
fn lost_perception_damps_after_its_timeout() {
    let faults = Faults { localization_stops_after_s: Some(0.2), ..Faults::default() };
    let extra = ["deploy.safety.perception_timeout_s=0.1"];
    let t = fires(&extra, faults, Scripted::default(), "perception_lost", 0.3, 0.38);
    assert!(t.is_none_or(|t| matches!(t, Trigger::PerceptionLost { age_s } if age_s > 0.1)));
}

#[test]
fn an_operator_stop_damps_on_the_next_tick() {
    let stop = Arc::new(AtomicBool::new(false));
    let actor = Scripted { stop_at: Some((10, stop.clone())), ..Scripted::default() };
    let Some((ep, log, _)) = episode(&[], Faults::default(), actor, &stop, stepped()) else { return };
    assert_eq!(ep.trigger, Some(Trigger::OperatorStop));
    let after = log.stop_tick().saturating_sub(log.policy_start()).as_secs_f32();
    assert!((after - 11.0 * PERIOD_S).abs() < 1e-4, "stopped {after} s after the policy started");
}

#[test]
fn the_watchdog_damps_a_stalled_loop_from_its_own_thread() {
    let stall = Duration::from_millis(400);
    let actor = Scripted { stall_at: Some((10, stall)), ..Scripted::default() };
    let Some((ep, log, sink)) =
        episode(&[], Faults::default(), actor, &AtomicBool::new(false), Arc::new(MonotonicClock::new()))
    else {
        return;
    };
    assert_eq!(ep.trigger, Some(Trigger::Watchdog), "{ep:?}");
    log.stop_tick();
    // While the loop slept inside the actor, damping went out from the watchdog's thread:
    // between the last policy command and the loop's next command, at least one damping one.
    let sent = sink.sent.lock().unwrap();
    let gaps: Vec<usize> =
        (1..sent.len()).filter(|&k| sent[k].0 - sent[k - 1].0 > Duration::from_millis(50)).collect();
    let k = *gaps.first().expect("no stall seen in the commands");
    let during: Vec<bool> =
        sent[k..].iter().take_while(|(t, _)| *t < sent[k - 1].0 + stall).map(|x| x.1).collect();
    assert!(!during.is_empty() && during.iter().all(|&d| d), "commands during the stall: {during:?}");
    let first = sent[k].0 - sent[k - 1].0;
    assert!(
        first < Duration::from_millis(100 + 40),
        "the watchdog's first damping came {first:?} after the last tick"
    );
}
