//! Observations: task-defined groups of named slices computed from a snapshot and the object
//! estimates, each term declaring the scene objects it reads and the mask it sees them through.
//!
//! The actor's task observation reads the *masked* estimates (what the robot can know), the
//! critic's privileged observation reads the true poses; deployment feeds the perception
//! crate's estimates to the very same [`Observation`].

use super::{Mask, ObjectEstimate, Snapshot};
pub use physhsi_learn::env::{ObsSchema, ObsSlice};
use std::sync::Arc;

/// Makes the training-time perception model of one observed object: a fresh mask for every
/// environment (masks hold per-episode state).
pub type MaskFactory = Arc<dyn Fn() -> Box<dyn Mask> + Send + Sync>;

/// A scene object an observation term reads, with the mask it is perceived through in training.
#[derive(Clone)]
pub struct ObservedObject {
    /// The scene object's name (as the task's scene names it).
    pub name: String,
    /// Its training-time perception model.
    pub mask: MaskFactory,
}

impl ObservedObject {
    /// Object `name` seen through the masks `mask` makes.
    pub fn new(name: &str, mask: MaskFactory) -> Self {
        Self { name: name.into(), mask }
    }
}

impl std::fmt::Debug for ObservedObject {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ObservedObject").field("name", &self.name).finish_non_exhaustive()
    }
}

/// A group of observation values with a fixed, named layout.
pub trait Observation: Send + Sync {
    /// The ordered named slices this observation writes.
    fn schema(&self) -> ObsSchema;

    /// The scene objects this term reads, in the order of the estimates [`Observation::write`]
    /// gets, each with its mask: the term owns its perception model. The generic env makes one
    /// mask per environment from it. Default: none; a term that declares none is given the
    /// objects of [`super::TaskEnv::observed_objects`] instead (the older way to declare them).
    fn objects(&self) -> Vec<ObservedObject> {
        Vec::new()
    }

    /// Appends `schema().dim()` values for state `s`, given one estimate per object this term
    /// declares (or, for a term that declares none, per object of
    /// [`super::TaskEnv::observed_objects`]).
    fn write(&self, s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>);
}

/// Several observation terms written one after another: the schema is their slices in order,
/// the values each term's values in order (e.g. stand-up's chair pose and goal position), the
/// objects each term's objects in order. When any term declares objects, each term is given the
/// estimates of its own; when none does, each is given all of them.
pub struct ObservationList {
    terms: Vec<Box<dyn Observation>>,
    /// How many objects each term declares.
    object_counts: Vec<usize>,
}

impl ObservationList {
    /// The terms `terms`, in order.
    pub fn new(terms: Vec<Box<dyn Observation>>) -> Self {
        let object_counts = terms.iter().map(|t| t.objects().len()).collect();
        Self { terms, object_counts }
    }
}

impl Observation for ObservationList {
    fn schema(&self) -> ObsSchema {
        ObsSchema::new(self.terms.iter().flat_map(|t| t.schema().slices.into_iter().map(|s| (s.name, s.len))))
    }

    fn objects(&self) -> Vec<ObservedObject> {
        self.terms.iter().flat_map(|t| t.objects()).collect()
    }

    fn write(&self, s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
        if self.object_counts.iter().all(|&n| n == 0) {
            self.terms.iter().for_each(|t| t.write(s, objects, out));
            return;
        }
        let mut start = 0;
        for (term, &n) in self.terms.iter().zip(&self.object_counts) {
            let end = (start + n).min(objects.len());
            term.write(s, &objects[start.min(end)..end], out);
            start += n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::test_support::resting_snapshot;
    use crate::task::{EstimateState, Pose, estimate_in_base};
    use physhsi_math::{Quat, Vec3};

    /// Writes the x of each estimate it is given, after a marker; declares `objects` objects.
    struct Xs {
        marker: f32,
        objects: usize,
    }

    struct Blind;

    impl Mask for Blind {
        fn reset(&mut self, _rng: &mut dyn rand::RngCore) {}
        fn perceive(&mut self, s: &Snapshot, truth: &Pose, _rng: &mut dyn rand::RngCore) -> ObjectEstimate {
            estimate_in_base(s, truth, EstimateState::Masked, 0.0)
        }
    }

    impl Observation for Xs {
        fn schema(&self) -> ObsSchema {
            ObsSchema::new([(format!("xs{}", self.marker), 1)])
        }
        fn objects(&self) -> Vec<ObservedObject> {
            let mask: MaskFactory = Arc::new(|| Box::new(Blind));
            (0..self.objects).map(|i| ObservedObject::new(&format!("o{i}"), mask.clone())).collect()
        }
        fn write(&self, _s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
            out.push(self.marker);
            out.extend(objects.iter().map(|e| e.pose.translation.vector.x));
        }
    }

    fn estimates(s: &Snapshot, xs: &[f32]) -> Vec<ObjectEstimate> {
        xs.iter()
            .map(|&x| {
                let world = Pose::new(s.base.pos + Vec3::new(x, 0.0, 0.0), Quat::identity());
                estimate_in_base(s, &world, EstimateState::Fine, 0.0)
            })
            .collect()
    }

    #[test]
    fn each_term_gets_the_estimates_of_the_objects_it_declares() {
        let list = ObservationList::new(vec![
            Box::new(Xs { marker: -1.0, objects: 1 }),
            Box::new(Xs { marker: -2.0, objects: 0 }),
            Box::new(Xs { marker: -3.0, objects: 2 }),
        ]);
        let names: Vec<_> = list.objects().into_iter().map(|o| o.name).collect();
        assert_eq!(names, ["o0", "o0", "o1"]);
        let s = resting_snapshot();
        let mut out = Vec::new();
        list.write(&s, &estimates(&s, &[1.0, 2.0, 3.0]), &mut out);
        let rounded: Vec<f32> = out.iter().map(|v| (v * 1e4).round() / 1e4).collect();
        assert_eq!(rounded, [-1.0, 1.0, -2.0, -3.0, 2.0, 3.0]);
    }

    #[test]
    fn terms_that_declare_nothing_each_get_every_estimate() {
        let list = ObservationList::new(vec![
            Box::new(Xs { marker: -1.0, objects: 0 }),
            Box::new(Xs { marker: -2.0, objects: 0 }),
        ]);
        assert!(list.objects().is_empty());
        let s = resting_snapshot();
        let mut out = Vec::new();
        list.write(&s, &estimates(&s, &[1.0, 2.0]), &mut out);
        let rounded: Vec<f32> = out.iter().map(|v| (v * 1e4).round() / 1e4).collect();
        assert_eq!(rounded, [-1.0, 1.0, 2.0, -2.0, 1.0, 2.0]);
    }
}
