//! Running a task: building its environment from the effective settings, training, evaluation.

pub mod bench;
mod build;
pub mod curves;
pub mod deploy;
pub mod eval;
pub mod export;
pub mod info_stats;
pub mod info_traces;
pub mod milestones;
mod settings;
#[cfg(any(test, feature = "test-support"))]
pub mod smoke;
pub mod train;
mod trainer;
pub mod trajectories;

pub use build::{BuiltTask, build_task};
pub use settings::{ConfigLayers, RunSettings, default_table};
pub use trainer::Trainer;
