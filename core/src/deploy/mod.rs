//! The deployment runtime: a trained policy on a G1 (or the simulated one) at 50 Hz.
//!
//! - [`robot`]: what the runtime exchanges with a robot, independent of the transport;
//! - [`input`]: the actor's input from the robot's state, with training's builder;
//! - [`runtime`]: the control loop, its start-up sequence and the safety triggers ([`safety`])
//!   checked every tick, with a [`watchdog`] beside it;
//! - [`clock`], [`timing`]: the loop's clock and tick statistics;
//! - [`record`]: the MCAP deploy log;
//! - [`perception_node`]: odometry and camera frames → AprilTags → the coarse-to-fine estimator
//!   → the localization;
//! - [`sim_robot`]: the simulated robot rehearsals run against, its odometry and head camera
//!   simulated by [`sim_sensors`];
//! - [`config`]: the `deploy` settings section;
//! - [`foreign`]: how a policy trained elsewhere maps onto our input and action, and
//!   `onnx_engine` (feature `onnx-engine`): such a policy as ONNX, run by tract.

pub mod clock;
pub mod config;
pub mod dds;
pub mod foreign;
pub mod input;
#[cfg(feature = "onnx-engine")]
pub mod onnx_engine;
pub mod perception_node;
pub mod record;
pub mod robot;
pub mod runtime;
pub mod safety;
pub mod sim_robot;
pub mod sim_sensors;
pub mod timing;
pub mod watchdog;

pub use config::{DeployConfig, LocalizationSource, PerceptionConfig, SafetyConfig};
pub use runtime::{ActionMapping, Actor, DeployEpisode, DeployRuntime, Phase};
