//! The Unitree G1's low-level interface: the `unitree_hg` messages ([`msg`]), Unitree's CRC of
//! them ([`crc`]), the motor slots against the project's joint order ([`motors`]), and DDS
//! endpoints for the controller's and the robot's side ([`transport`]), so that the deploy
//! runtime talks to a real G1 and to the simulated one over the same topics.

pub mod crc;
pub mod isolation;
pub mod motors;
pub mod msg;
pub mod remote;
pub mod transport;

pub use crc::{low_cmd_crc, low_state_crc};
pub use motors::MotorMap;
pub use msg::{ImuState, LocalizationMsg, LowCmd, LowState, MOTOR_SLOTS, MotorCmd, MotorState, ObjectPose};
pub use transport::{ControllerEndpoint, DdsConfig, DdsFailure, RobotEndpoint};
