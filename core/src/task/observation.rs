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

/// Several observation terms written one after another: the schema is their slices in order,
/// the values each term's values in order (e.g. stand-up's chair pose and goal position).
pub struct ObservationList(Vec<Box<dyn Observation>>);

impl ObservationList {
    /// The terms `terms`, in order.
    pub fn new(terms: Vec<Box<dyn Observation>>) -> Self {
        Self(terms)
    }
}

impl Observation for ObservationList {
    fn schema(&self) -> ObsSchema {
        ObsSchema::new(self.0.iter().flat_map(|t| t.schema().slices.into_iter().map(|s| (s.name, s.len))))
    }

    fn write(&self, s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
        for term in &self.0 {
            term.write(s, objects, out);
        }
    }
}
