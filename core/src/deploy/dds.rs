//! The runtime's robot over DDS ([`DdsLink`], a real G1 or `physhsi robot sim`), and the
//! simulated robot served over DDS in real time ([`serve`]).
//!
//! Conversions between the `unitree_hg` messages and the runtime's types live here: the motor
//! slots by [`MotorMap`], the IMU quaternion's (w, x, y, z) order, the remote's buttons, the
//! CRC on both sides (a state or command with a wrong CRC is dropped and counted, as the robot
//! drops such a command).

use super::clock::Clock;
use super::robot::{
    CommandSink, Localization, LocalizedObject, MotorCommand, RemoteButtons, RobotLink, RobotReading,
};
use super::sim_robot::SimRobot;
use crate::task::{EstimateState, NUM_JOINTS, Pose};
use nalgebra::{Quaternion, UnitQuaternion};
use physhsi_math::{Quat, Vec3};
use physhsi_robot::{
    ControllerEndpoint, DdsConfig, LocalizationMsg, LowCmd, LowState, MOTOR_SLOTS, MotorMap, ObjectPose,
    RobotEndpoint, low_cmd_crc, low_state_crc, remote,
};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The `mode_machine` the simulated robot reports (any value works: the runtime echoes it).
pub const SIM_MODE_MACHINE: u8 = 5;

fn quat_wxyz(q: &[f32; 4]) -> Quat {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

fn wxyz(q: &Quat) -> [f32; 4] {
    [q.w, q.i, q.j, q.k]
}

/// A `LowState_` as the runtime reads it, received at `received`.
pub fn reading_from_low_state(m: &LowState, map: &MotorMap, received: Duration) -> RobotReading {
    let slots = |f: fn(&physhsi_robot::MotorState) -> f32| -> [f32; MOTOR_SLOTS] {
        std::array::from_fn(|k| f(&m.motor_state[k]))
    };
    let imu = &m.imu_state;
    RobotReading {
        received,
        q: map.joints_from_slots(&slots(|s| s.q)),
        qd: map.joints_from_slots(&slots(|s| s.dq)),
        tau_est: map.joints_from_slots(&slots(|s| s.tau_est)),
        imu_rot: quat_wxyz(&imu.quaternion),
        gyro: Vec3::from(imu.gyroscope),
        buttons: RemoteButtons {
            stop: remote::select_pressed(&m.wireless_remote),
            start: remote::start_pressed(&m.wireless_remote),
        },
    }
}

/// A state reading as a `LowState_` with its CRC (the simulated robot's side).
pub fn low_state_from_reading(r: &RobotReading, map: &MotorMap, tick_ms: u32) -> LowState {
    let mut m = LowState { mode_machine: SIM_MODE_MACHINE, tick: tick_ms, ..LowState::default() };
    for j in 0..NUM_JOINTS {
        let s = &mut m.motor_state[map.slot(j)];
        s.mode = 1;
        s.q = r.q[j];
        s.dq = r.qd[j];
        s.tau_est = r.tau_est[j];
    }
    m.imu_state.quaternion = wxyz(&r.imu_rot);
    m.imu_state.gyroscope = [r.gyro.x, r.gyro.y, r.gyro.z];
    let g = r.imu_rot.inverse_transform_vector(&Vec3::new(0.0, 0.0, 9.81));
    m.imu_state.accelerometer = [g.x, g.y, g.z];
    let (roll, pitch, yaw) = r.imu_rot.euler_angles();
    m.imu_state.rpy = [roll, pitch, yaw];
    remote::set_buttons(&mut m.wireless_remote, r.buttons.start, r.buttons.stop);
    m.crc = low_state_crc(&m);
    m
}

/// A motor command as a `LowCmd_` with its CRC: the 29 joints enabled, the other slots
/// disabled, PR ankle mode, `mode_machine` echoed from the robot.
pub fn low_cmd_from_command(cmd: &MotorCommand, map: &MotorMap, mode_machine: u8) -> LowCmd {
    let mut m = LowCmd { mode_pr: 0, mode_machine, ..LowCmd::default() };
    for j in 0..NUM_JOINTS {
        let c = &mut m.motor_cmd[map.slot(j)];
        c.mode = 1;
        c.q = cmd.q[j];
        c.dq = cmd.dq[j];
        c.tau = cmd.tau[j];
        c.kp = cmd.kp[j];
        c.kd = cmd.kd[j];
    }
    m.crc = low_cmd_crc(&m);
    m
}

/// A `LowCmd_` as the motors apply it: disabled slots give no torque.
pub fn command_from_low_cmd(m: &LowCmd, map: &MotorMap) -> MotorCommand {
    let mut cmd = MotorCommand::disabled();
    for j in 0..NUM_JOINTS {
        let c = &m.motor_cmd[map.slot(j)];
        if c.mode == 1 {
            cmd.q[j] = c.q;
            cmd.dq[j] = c.dq;
            cmd.tau[j] = c.tau;
            cmd.kp[j] = c.kp;
            cmd.kd[j] = c.kd;
        }
    }
    cmd
}

/// A localization message as the runtime reads it.
pub fn localization_from_msg(m: &LocalizationMsg, received: Duration) -> Localization {
    Localization {
        received,
        pelvis: Pose::new(Vec3::from(m.pelvis_position), quat_wxyz(&m.pelvis_quaternion)),
        objects: m
            .objects
            .iter()
            .map(|o| LocalizedObject {
                name: o.name.clone(),
                pose: Pose::new(Vec3::from(o.position), quat_wxyz(&o.quaternion)),
                half_extents: Vec3::from(o.half_extents),
                estimate: EstimateState::from_name(&o.estimate),
            })
            .collect(),
    }
}

/// A localization as a message.
pub fn msg_from_localization(l: &Localization, stamp_ms: u32) -> LocalizationMsg {
    let v = |p: &Vec3| [p.x, p.y, p.z];
    LocalizationMsg {
        stamp_ms,
        pelvis_position: v(&l.pelvis.pos),
        pelvis_quaternion: wxyz(&l.pelvis.rot),
        objects: l
            .objects
            .iter()
            .map(|o| ObjectPose {
                name: o.name.clone(),
                position: v(&o.pose.pos),
                quaternion: wxyz(&o.pose.rot),
                half_extents: v(&o.half_extents),
                estimate: o.estimate.map_or_else(String::new, |e| e.name().to_string()),
            })
            .collect(),
    }
}

/// The command side of a [`DdsLink`], shared with the watchdog.
struct DdsCommands {
    endpoint: Arc<ControllerEndpoint>,
    map: MotorMap,
    mode_machine: AtomicU8,
}

impl CommandSink for DdsCommands {
    fn send(&self, cmd: &MotorCommand) -> anyhow::Result<()> {
        let m = low_cmd_from_command(cmd, &self.map, self.mode_machine.load(Ordering::Acquire));
        Ok(self.endpoint.send_command(m)?)
    }
}

/// The newest messages, stamped when they arrived.
#[derive(Default)]
struct Inbox {
    state: Option<RobotReading>,
    localization: Option<Localization>,
    bad_crc: u64,
}

/// A robot over DDS: `rt/lowstate` and the localization in, `rt/lowcmd` out. A receiver
/// thread takes the messages as they arrive (every [`RECEIVE_POLL`]) and stamps them with the
/// runtime's clock, so a state's age is how long ago it arrived, not when the loop looked.
pub struct DdsLink {
    inbox: Arc<Mutex<Inbox>>,
    commands: Arc<DdsCommands>,
    quit: Arc<AtomicBool>,
    receiver: Option<std::thread::JoinHandle<()>>,
}

/// How often the receiver thread looks for new messages.
pub const RECEIVE_POLL: Duration = Duration::from_micros(500);

impl DdsLink {
    /// Joins `cfg`'s domain and waits up to `timeout` for the robot's endpoints.
    pub fn connect(cfg: &DdsConfig, clock: Arc<dyn Clock>, timeout: Duration) -> anyhow::Result<Self> {
        let endpoint = Arc::new(ControllerEndpoint::open(cfg)?);
        endpoint.wait_for_robot(timeout).map_err(|e| {
            anyhow::anyhow!(
                "{e}: is the robot (or `physhsi robot sim`) running on DDS domain {} and interface {}?",
                cfg.domain_id,
                cfg.interface.as_deref().unwrap_or("(any)")
            )
        })?;
        let commands = Arc::new(DdsCommands {
            endpoint: endpoint.clone(),
            map: MotorMap::g1(),
            mode_machine: AtomicU8::new(0),
        });
        let inbox = Arc::new(Mutex::new(Inbox::default()));
        let quit = Arc::new(AtomicBool::new(false));
        let receiver = {
            let (inbox, quit, commands) = (inbox.clone(), quit.clone(), commands.clone());
            std::thread::Builder::new().name("physhsi-dds-receiver".into()).spawn(move || {
                while !quit.load(Ordering::Acquire) {
                    let state = endpoint.take_state();
                    let loc = endpoint.take_localization();
                    if state.is_some() || loc.is_some() {
                        let now = clock.now();
                        let Ok(mut inbox) = inbox.lock() else { return };
                        if let Some(m) = state {
                            if low_state_crc(&m) == m.crc {
                                commands.mode_machine.store(m.mode_machine, Ordering::Release);
                                inbox.state = Some(reading_from_low_state(&m, &commands.map, now));
                            } else {
                                inbox.bad_crc += 1;
                                tracing::warn!(count = inbox.bad_crc, "dropped a LowState_ with a wrong CRC");
                            }
                        }
                        if let Some(m) = loc {
                            inbox.localization = Some(localization_from_msg(&m, now));
                        }
                    }
                    std::thread::sleep(RECEIVE_POLL);
                }
            })?
        };
        Ok(Self { inbox, commands, quit, receiver: Some(receiver) })
    }

    /// States dropped for a wrong CRC so far.
    pub fn bad_crc(&self) -> u64 {
        self.inbox.lock().map(|i| i.bad_crc).unwrap_or(0)
    }
}

impl Drop for DdsLink {
    fn drop(&mut self) {
        self.quit.store(true, Ordering::Release);
        if let Some(r) = self.receiver.take() {
            let _ = r.join();
        }
    }
}

impl RobotLink for DdsLink {
    fn latest_state(&mut self) -> Option<RobotReading> {
        self.inbox.lock().ok()?.state.take()
    }

    fn latest_localization(&mut self) -> Option<Localization> {
        self.inbox.lock().ok()?.localization.take()
    }

    fn commands(&self) -> Arc<dyn CommandSink> {
        self.commands.clone()
    }
}

/// What the served simulated robot did.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct ServeStats {
    /// Physics substeps run.
    pub substeps: u64,
    /// Commands applied.
    pub commands: u64,
    /// Commands dropped for a wrong CRC.
    pub bad_crc: u64,
    /// Substeps that started more than one substep late (the simulation fell behind real time).
    pub late_substeps: u64,
}

/// Serves `robot` on `cfg`'s domain in real time: one physics substep per substep period,
/// a state message after each, a localization every control period, the newest command
/// applied (damping until the first arrives), until `done()` or `quit`. Waits up to
/// `timeout` for a controller first, and stops (an error) when its commands stop for as long.
pub fn serve(
    robot: Arc<Mutex<SimRobot>>,
    cfg: &DdsConfig,
    timeout: Duration,
    quit: &AtomicBool,
    done: impl Fn(&SimRobot) -> bool,
) -> anyhow::Result<ServeStats> {
    let endpoint = RobotEndpoint::open(cfg)?;
    endpoint.wait_for_controller(timeout)?;
    let map = MotorMap::g1();
    let clock = super::clock::MonotonicClock::new();
    let (substep, decimation) = {
        let r = robot.lock().map_err(|_| anyhow::anyhow!("the simulated robot's lock is poisoned"))?;
        (Duration::from_secs_f32(r.substep_s()), r.decimation())
    };
    let mut cmd = super::robot::damping(0.0);
    let mut stats = ServeStats::default();
    let mut k = 0u64;
    let mut last_command = clock.now();
    while !quit.load(Ordering::Acquire) {
        let deadline = substep * k as u32;
        k += 1;
        if clock.now() > deadline + substep {
            stats.late_substeps += 1;
        }
        clock.sleep_until(deadline);
        if let Some(m) = endpoint.take_command() {
            last_command = clock.now();
            if low_cmd_crc(&m) == m.crc {
                cmd = command_from_low_cmd(&m, &map);
                stats.commands += 1;
            } else {
                stats.bad_crc += 1;
            }
        }
        anyhow::ensure!(
            clock.now().saturating_sub(last_command) < timeout,
            "the controller sent no command for {:.0} s: it is gone (served {} commands)",
            timeout.as_secs_f32(),
            stats.commands
        );
        let mut r = robot.lock().map_err(|_| anyhow::anyhow!("the simulated robot's lock is poisoned"))?;
        r.advance(&cmd, 1)?;
        stats.substeps += 1;
        let now = clock.now();
        let tick_ms = now.as_millis() as u32;
        if let Some(reading) = r.reading(now) {
            endpoint.send_state(low_state_from_reading(&reading, &map, tick_ms))?;
        }
        if stats.substeps.is_multiple_of(decimation as u64)
            && let Some(l) = r.localization(now)
        {
            endpoint.send_localization(msg_from_localization(&l, tick_ms))?;
        }
        if done(&r) {
            break;
        }
    }
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_and_command_round_trip_through_the_messages() {
        let map = MotorMap::g1();
        let r = RobotReading {
            received: Duration::from_millis(3),
            q: std::array::from_fn(|j| 0.01 * j as f32),
            qd: std::array::from_fn(|j| -0.02 * j as f32),
            tau_est: std::array::from_fn(|j| 0.5 * j as f32),
            imu_rot: UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
            gyro: Vec3::new(0.1, 0.2, 0.3),
            buttons: RemoteButtons { stop: true, start: false },
        };
        let m = low_state_from_reading(&r, &map, 1234);
        assert_eq!(low_state_crc(&m), m.crc);
        let back = reading_from_low_state(&m, &map, r.received);
        assert_eq!((back.q, back.qd, back.tau_est, back.buttons), (r.q, r.qd, r.tau_est, r.buttons));
        assert!(back.imu_rot.angle_to(&r.imu_rot) < 1e-6);
        assert!((m.imu_state.rpy[2] - 0.3).abs() < 1e-5);

        let mut cmd = MotorCommand::disabled();
        cmd.q = r.q;
        cmd.kp = [40.0; NUM_JOINTS];
        cmd.kd = r.tau_est;
        let low = low_cmd_from_command(&cmd, &map, 9);
        assert_eq!((low.mode_machine, low_cmd_crc(&low)), (9, low.crc));
        assert!(low.motor_cmd[29..].iter().all(|c| c.mode == 0));
        assert_eq!(command_from_low_cmd(&low, &map), cmd);
        // A disabled slot applies nothing.
        let mut off = low.clone();
        off.motor_cmd[3].mode = 0;
        let applied = command_from_low_cmd(&off, &map);
        assert_eq!((applied.kp[3], applied.kd[3], applied.q[3]), (0.0, 0.0, 0.0));
    }
}
