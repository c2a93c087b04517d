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
pub mod observe;
pub mod profile;
pub mod rewards;
pub mod task;

/// Re-exported so task crates can register without depending on `inventory` themselves.
pub use inventory;
pub use profile::Profile;
