//! The deploy log: every tick (state, localization, action, command, timing) and every safety
//! event, to MCAP as JSON with JSON Schemas (Foxglove plots them; `physhsi perception replay`
//! and the recording reader open the file), plus the pelvis pose as a frame transform.

use super::robot::{Localization, MotorCommand, RobotReading};
use super::runtime::Phase;
use super::safety::Trigger;
use crate::task::JointVec;
use physhsi_math::quat_to_xyzw;
use physhsi_record::{JsonSchema, Recorder, Time, Transform, topics};
use serde::Serialize;
use std::path::Path;
use std::time::Duration;

/// Topic of the per-tick records.
pub const TICK_TOPIC: &str = "/deploy/tick";
/// Topic of the safety events.
pub const SAFETY_TOPIC: &str = "/deploy/safety";

/// What one tick saw and did.
pub struct TickRecord<'a> {
    /// Tick start on the runtime's clock.
    pub time: Duration,
    /// Phase after the tick.
    pub phase: Phase,
    /// Newest robot state.
    pub reading: Option<&'a RobotReading>,
    /// Newest localization.
    pub localization: Option<&'a Localization>,
    /// The policy's action, on policy ticks.
    pub action: Option<&'a JointVec>,
    /// The command sent.
    pub command: &'a MotorCommand,
    /// Time the tick's work took.
    pub work: Duration,
}

/// Receives the runtime's ticks and events.
pub trait DeployLog {
    /// One tick.
    fn tick(&mut self, t: &TickRecord<'_>) -> anyhow::Result<()>;
    /// A safety trigger that fired at `time` in `phase`.
    fn safety(&mut self, time: Duration, phase: Phase, trigger: &Trigger) -> anyhow::Result<()>;
}

/// A log that keeps nothing.
pub struct NoLog;

impl DeployLog for NoLog {
    fn tick(&mut self, _: &TickRecord<'_>) -> anyhow::Result<()> {
        Ok(())
    }
    fn safety(&mut self, _: Duration, _: Phase, _: &Trigger) -> anyhow::Result<()> {
        Ok(())
    }
}

/// A tick as written (JSON).
#[derive(Serialize, schemars::JsonSchema)]
struct TickMessage {
    /// Seconds since the runtime started.
    t: f64,
    /// Phase after the tick.
    phase: String,
    /// Age of the newest state (ms), null before the first.
    state_age_ms: Option<f32>,
    /// Joint positions (rad).
    q: Option<Vec<f32>>,
    /// Joint velocities (rad/s).
    qd: Option<Vec<f32>>,
    /// IMU orientation [x, y, z, w].
    imu_xyzw: Option<[f32; 4]>,
    /// IMU angular velocity, pelvis frame (rad/s).
    gyro: Option<[f32; 3]>,
    /// Localized pelvis position (m).
    pelvis_pos: Option<[f32; 3]>,
    /// Localized objects: name and position (m).
    objects: Vec<(String, [f32; 3])>,
    /// The policy's action.
    action: Option<Vec<f32>>,
    /// Commanded PD targets (rad).
    cmd_q: Vec<f32>,
    /// Commanded position gains.
    cmd_kp: Vec<f32>,
    /// Commanded velocity gains.
    cmd_kd: Vec<f32>,
    /// Work of the tick (µs).
    work_us: f32,
}

/// A safety event as written (JSON).
#[derive(Serialize, schemars::JsonSchema)]
struct SafetyMessage {
    /// Seconds since the runtime started.
    t: f64,
    /// The phase it fired in.
    phase: String,
    /// The trigger's name.
    trigger: String,
    /// The trigger with its values, as JSON text.
    detail: String,
}

/// The deploy log in an MCAP file.
pub struct McapDeployLog {
    recorder: Option<Recorder>,
    tick_schema: JsonSchema,
    safety_schema: JsonSchema,
    base: Duration,
}

fn name_of(phase: Phase) -> String {
    serde_json::to_value(phase).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default()
}

impl McapDeployLog {
    /// Starts a log at `path` (written atomically by [`McapDeployLog::finish`]); `base` is the
    /// clock time that becomes the file's time 0.
    pub fn create(path: &Path, base: Duration) -> anyhow::Result<Self> {
        Ok(Self {
            recorder: Some(Recorder::create(path)?),
            tick_schema: JsonSchema::derive::<TickMessage>("physhsi.DeployTick")?,
            safety_schema: JsonSchema::derive::<SafetyMessage>("physhsi.DeploySafety")?,
            base,
        })
    }

    fn time(&self, t: Duration) -> anyhow::Result<Time> {
        Ok(Time::from_secs_f64(t.saturating_sub(self.base).as_secs_f64())?)
    }

    fn recorder(&mut self) -> anyhow::Result<&mut Recorder> {
        self.recorder.as_mut().ok_or_else(|| anyhow::anyhow!("the deploy log was already finished"))
    }

    /// Closes the file and moves it into place.
    pub fn finish(mut self) -> anyhow::Result<()> {
        if let Some(r) = self.recorder.take() {
            r.finish()?;
        }
        Ok(())
    }
}

impl DeployLog for McapDeployLog {
    fn tick(&mut self, t: &TickRecord<'_>) -> anyhow::Result<()> {
        let time = self.time(t.time)?;
        let msg = TickMessage {
            t: t.time.saturating_sub(self.base).as_secs_f64(),
            phase: name_of(t.phase),
            state_age_ms: t.reading.map(|r| t.time.saturating_sub(r.received).as_secs_f32() * 1e3),
            q: t.reading.map(|r| r.q.to_vec()),
            qd: t.reading.map(|r| r.qd.to_vec()),
            imu_xyzw: t.reading.map(|r| quat_to_xyzw(&r.imu_rot)),
            gyro: t.reading.map(|r| [r.gyro.x, r.gyro.y, r.gyro.z]),
            pelvis_pos: t.localization.map(|l| [l.pelvis.pos.x, l.pelvis.pos.y, l.pelvis.pos.z]),
            objects: t
                .localization
                .map(|l| {
                    l.objects
                        .iter()
                        .map(|o| (o.name.clone(), [o.pose.pos.x, o.pose.pos.y, o.pose.pos.z]))
                        .collect()
                })
                .unwrap_or_default(),
            action: t.action.map(|a| a.to_vec()),
            cmd_q: t.command.q.to_vec(),
            cmd_kp: t.command.kp.to_vec(),
            cmd_kd: t.command.kd.to_vec(),
            work_us: t.work.as_secs_f32() * 1e6,
        };
        let schema = self.tick_schema.clone();
        let pelvis = t.localization.map(|l| {
            nalgebra::Isometry3::from_parts(
                l.pelvis.pos.into(),
                t.reading.map_or(l.pelvis.rot, |r| r.imu_rot),
            )
        });
        let rec = self.recorder()?;
        rec.log_json(TICK_TOPIC, time, &schema, &msg)?;
        if let Some(p) = pelvis {
            rec.frame_transforms(topics::TF, time, &[Transform::new(topics::WORLD_FRAME, "pelvis", &p)])?;
        }
        Ok(())
    }

    fn safety(&mut self, time: Duration, phase: Phase, trigger: &Trigger) -> anyhow::Result<()> {
        let msg = SafetyMessage {
            t: time.saturating_sub(self.base).as_secs_f64(),
            phase: name_of(phase),
            trigger: trigger.name().to_string(),
            detail: serde_json::to_string(trigger)?,
        };
        let (at, schema) = (self.time(time)?, self.safety_schema.clone());
        self.recorder()?.log_json(SAFETY_TOPIC, at, &schema, &msg)?;
        Ok(())
    }
}
