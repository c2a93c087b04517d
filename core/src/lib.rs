//! The PhysHSI framework core.
//!
//! `physhsi-core` defines what a task is ([`task::Task`] and its building blocks), finds the tasks
//! that crates registered ([`task::registered_tasks`]), layers configuration
//! ([`config`], [`profile`]), and provides the command-line interface as a library
//! ([`cli::run`]) so that a third-party binary that names its own task crates gets the full
//! `physhsi` CLI with three lines of code:
//!
//! ```ignore
//! use my_task as _; // link the crate so its registration runs
//! fn main() -> std::process::ExitCode { physhsi_core::cli::run() }
//! ```

pub mod cli;
pub mod config;
pub mod data;
pub mod deploy;
pub mod env;
pub mod observe;
pub mod profile;
pub mod rewards;
pub mod run;
pub mod scene_record;
pub mod task;

/// Re-exported so task crates can register without depending on `inventory` themselves.
pub use inventory;
/// The learning core (networks, PPO, AMP, runner).
pub use physhsi_learn as learn;
/// Motion data: importer, motion library, AMP features, RSI.
pub use physhsi_motion as motion;
/// Perception: camera, AprilTag, coarse-to-fine estimator, visibility.
pub use physhsi_perception as perception;
/// MCAP recording with Foxglove schemas.
pub use physhsi_record as record;
/// The G1 simulator on rapier.
pub use physhsi_sim as sim;
pub use profile::Profile;
