//! The G1's low-level messages, `unitree_hg::msg::dds_` of the Unitree SDK2 IDL, as DDS types
//! with the wire type names the robot uses.
//!
//! Field order and types follow the IDL (and the SDK's CRC packing, [`crate::crc`]): a
//! `LowCmd_` is mode_pr, mode_machine, 35 motor commands, 4 reserved words and the CRC; a
//! `LowState_` is version, mode_pr, mode_machine, tick, the IMU, 35 motor states, the wireless
//! remote's 40 bytes, 4 reserved words and the CRC. Extensibility is `final`, as the SDK's
//! CycloneDDS-generated types are, so the CDR encoding is the plain XCDR1 struct layout.

use dust_dds::infrastructure::type_support::DdsType;

/// Motor slots in every message (the G1 uses the first 29).
pub const MOTOR_SLOTS: usize = 35;

/// DDS topic of the robot's state.
pub const LOW_STATE_TOPIC: &str = "rt/lowstate";
/// DDS topic of the commands to the robot.
pub const LOW_CMD_TOPIC: &str = "rt/lowcmd";
/// Wire type name of [`LowState`].
pub const LOW_STATE_TYPE: &str = "unitree_hg::msg::dds_::LowState_";
/// Wire type name of [`LowCmd`].
pub const LOW_CMD_TYPE: &str = "unitree_hg::msg::dds_::LowCmd_";

/// One motor's command (`MotorCmd_`): τ = kp·(q − q_m) + kd·(dq − dq_m) + tau on the motor
/// driver, when `mode` is 1 (enabled).
#[derive(Debug, Clone, Copy, PartialEq, Default, DdsType)]
#[dust_dds(name = "unitree_hg::msg::dds_::MotorCmd_", nested)]
pub struct MotorCmd {
    /// 1 = enabled, 0 = disabled (the driver outputs no torque).
    pub mode: u8,
    /// Position target (rad).
    pub q: f32,
    /// Velocity target (rad/s).
    pub dq: f32,
    /// Feed-forward torque (N·m).
    pub tau: f32,
    /// Position gain (N·m/rad).
    pub kp: f32,
    /// Velocity gain (N·m·s/rad).
    pub kd: f32,
    /// Reserved.
    pub reserve: u32,
}

/// A command to every motor (`LowCmd_`).
#[derive(Debug, Clone, PartialEq, DdsType)]
#[dust_dds(name = "unitree_hg::msg::dds_::LowCmd_")]
pub struct LowCmd {
    /// Ankle mode: 0 = pitch/roll (PR, the URDF's joints), 1 = A/B motors.
    pub mode_pr: u8,
    /// Echo of the robot's `LowState_::mode_machine`; the robot drops a command that differs.
    pub mode_machine: u8,
    /// Per motor slot, in the SDK's motor order.
    pub motor_cmd: [MotorCmd; MOTOR_SLOTS],
    /// Reserved.
    pub reserve: [u32; 4],
    /// Unitree's CRC32 of everything before it ([`crate::crc::low_cmd_crc`]).
    pub crc: u32,
}

impl Default for LowCmd {
    fn default() -> Self {
        Self {
            mode_pr: 0,
            mode_machine: 0,
            motor_cmd: [MotorCmd::default(); MOTOR_SLOTS],
            reserve: [0; 4],
            crc: 0,
        }
    }
}

/// The IMU in the pelvis (`IMUState_`).
#[derive(Debug, Clone, Copy, PartialEq, Default, DdsType)]
#[dust_dds(name = "unitree_hg::msg::dds_::IMUState_", nested)]
pub struct ImuState {
    /// Orientation quaternion (w, x, y, z), pelvis to world.
    pub quaternion: [f32; 4],
    /// Angular velocity in the pelvis frame (rad/s).
    pub gyroscope: [f32; 3],
    /// Specific force in the pelvis frame (m/s²).
    pub accelerometer: [f32; 3],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f32; 3],
    /// Temperature (°C).
    pub temperature: i16,
}

/// One motor's state (`MotorState_`).
#[derive(Debug, Clone, Copy, PartialEq, Default, DdsType)]
#[dust_dds(name = "unitree_hg::msg::dds_::MotorState_", nested)]
pub struct MotorState {
    /// Driver mode.
    pub mode: u8,
    /// Position (rad).
    pub q: f32,
    /// Velocity (rad/s).
    pub dq: f32,
    /// Acceleration (rad/s²).
    pub ddq: f32,
    /// Estimated torque (N·m).
    pub tau_est: f32,
    /// Winding and case temperatures (°C).
    pub temperature: [i16; 2],
    /// Voltage (V).
    pub vol: f32,
    /// Sensor words.
    pub sensor: [u32; 2],
    /// Status bits.
    pub motorstate: u32,
    /// Reserved.
    pub reserve: [u32; 4],
}

/// The robot's state (`LowState_`), published by the robot at 500 Hz.
#[derive(Debug, Clone, PartialEq, DdsType)]
#[dust_dds(name = "unitree_hg::msg::dds_::LowState_")]
pub struct LowState {
    /// Firmware version words.
    pub version: [u32; 2],
    /// Ankle mode (see [`LowCmd::mode_pr`]).
    pub mode_pr: u8,
    /// The robot's machine type, echoed in every command.
    pub mode_machine: u8,
    /// Milliseconds since the robot booted.
    pub tick: u32,
    /// The pelvis IMU.
    pub imu_state: ImuState,
    /// Per motor slot, in the SDK's motor order.
    pub motor_state: [MotorState; MOTOR_SLOTS],
    /// The wireless remote's raw bytes.
    pub wireless_remote: [u8; 40],
    /// Reserved.
    pub reserve: [u32; 4],
    /// Unitree's CRC32 of everything before it ([`crate::crc::low_state_crc`]).
    pub crc: u32,
}

impl Default for LowState {
    fn default() -> Self {
        Self {
            version: [0; 2],
            mode_pr: 0,
            mode_machine: 0,
            tick: 0,
            imu_state: ImuState::default(),
            motor_state: [MotorState::default(); MOTOR_SLOTS],
            wireless_remote: [0; 40],
            reserve: [0; 4],
            crc: 0,
        }
    }
}

/// DDS topic of the localization (pelvis and scene objects in the odometry frame): physhsi's
/// own, published by the perception side (or the simulated robot) and read by the runtime.
pub const LOCALIZATION_TOPIC: &str = "rt/physhsi/localization";
/// Wire type name of [`LocalizationMsg`].
pub const LOCALIZATION_TYPE: &str = "physhsi::msg::dds_::Localization_";

/// A scene object's pose (`physhsi::msg::dds_::ObjectPose_`).
#[derive(Debug, Clone, PartialEq, Default, DdsType)]
#[dust_dds(name = "physhsi::msg::dds_::ObjectPose_", nested)]
pub struct ObjectPose {
    /// The task's name of the object.
    pub name: String,
    /// Centre position, odometry frame (m).
    pub position: [f32; 3],
    /// Orientation (w, x, y, z), odometry frame.
    pub quaternion: [f32; 4],
    /// Half extents of its box (m).
    pub half_extents: [f32; 3],
    /// The estimator's state (`coarse`, `fine`, `propagated`), or empty for a pose that is no
    /// estimate (the simulator's truth).
    pub estimate: String,
}

/// The pelvis and the objects in the odometry frame (`physhsi::msg::dds_::Localization_`).
#[derive(Debug, Clone, PartialEq, Default, DdsType)]
#[dust_dds(name = "physhsi::msg::dds_::Localization_")]
pub struct LocalizationMsg {
    /// Publisher's clock (ms).
    pub stamp_ms: u32,
    /// Pelvis position (m).
    pub pelvis_position: [f32; 3],
    /// Pelvis orientation (w, x, y, z).
    pub pelvis_quaternion: [f32; 4],
    /// The objects found.
    pub objects: Vec<ObjectPose>,
}
