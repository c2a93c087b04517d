//! Observations: task-defined groups of named slices computed from a snapshot and the object
//! estimates.
//!
//! The actor's task observation reads the *masked* estimates (what the robot can know), the
//! critic's privileged observation reads the true poses; deployment feeds the perception
//! crate's estimates to the very same [`Observation`].

use super::{ObjectEstimate, Snapshot};
pub use physhsi_learn::env::{ObsSchema, ObsSlice};

/// A group of observation values with a fixed, named layout.
pub trait Observation: Send + Sync {
    /// The ordered named slices this observation writes.
    fn schema(&self) -> ObsSchema;
    /// Appends `schema().dim()` values for state `s`, given one estimate per object the task
    /// observes (in the order of [`super::TaskEnv::observed_objects`]).
    fn write(&self, s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>);
}
