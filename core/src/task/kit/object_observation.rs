//! The object-pose observation term of the chair, bed and box tasks: one observed object's
//! position (3) and tan-norm rotation (6) in the pelvis frame, from its estimate (masked in
//! training, perception on the robot; see [`crate::task::object_observation`]), and the
//! position-only term of a goal point.

use crate::task::{
    ObjectEstimate, ObsSchema, Observation, Snapshot, masked_object_observation, object_observation,
};

/// Position and rotation of the `index`-th observed object, named `<name>_pos` and
/// `<name>_rot6d`.
#[derive(Debug, Clone)]
pub struct ObjectPoseObservation {
    name: String,
    index: usize,
}

impl ObjectPoseObservation {
    /// The term for the `index`-th object of [`crate::task::TaskEnv::observed_objects`],
    /// its slices named after `name`.
    pub fn new(name: &str, index: usize) -> Self {
        Self { name: name.into(), index }
    }
}

impl Observation for ObjectPoseObservation {
    fn schema(&self) -> ObsSchema {
        ObsSchema::new([(format!("{}_pos", self.name), 3), (format!("{}_rot6d", self.name), 6)])
    }

    fn write(&self, _s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
        match objects.get(self.index) {
            Some(est) => out.extend_from_slice(&object_observation(est)),
            // The env reports no estimate for the object: what a masked one reads as.
            None => out.extend_from_slice(&masked_object_observation()),
        }
    }
}

/// Position only (3, named `<name>_pos`) of the `index`-th observed object in the pelvis frame:
/// a goal point such as stand-up's target marker, whose orientation means nothing. A masked or
/// missing estimate reads as 0, as the release's masked positions do.
#[derive(Debug, Clone)]
pub struct ObjectPositionObservation {
    name: String,
    index: usize,
}

impl ObjectPositionObservation {
    /// The term for the `index`-th object of [`crate::task::TaskEnv::observed_objects`].
    pub fn new(name: &str, index: usize) -> Self {
        Self { name: name.into(), index }
    }
}

impl Observation for ObjectPositionObservation {
    fn schema(&self) -> ObsSchema {
        ObsSchema::new([(format!("{}_pos", self.name), 3)])
    }

    fn write(&self, _s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
        let full = objects.get(self.index).map_or_else(masked_object_observation, object_observation);
        out.extend_from_slice(&full[..3]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::test_support::resting_snapshot;
    use crate::task::{EstimateState, Pose, estimate_in_base};
    use physhsi_math::{Quat, Vec3};

    #[test]
    fn it_writes_the_indexed_estimate_in_the_pelvis_frame_and_the_mask_values_without_one() {
        let term = ObjectPoseObservation::new("bed", 1);
        let names: Vec<_> = term.schema().slices.iter().map(|s| (s.name.clone(), s.len)).collect();
        assert_eq!(names, [("bed_pos".to_string(), 3), ("bed_rot6d".to_string(), 6)]);
        let s = resting_snapshot();
        let est = |x: f32| {
            estimate_in_base(
                &s,
                &Pose::new(Vec3::new(x, 0.0, 0.8), Quat::identity()),
                EstimateState::Fine,
                0.0,
            )
        };
        let mut out = Vec::new();
        term.write(&s, &[est(1.0), est(2.0)], &mut out);
        assert_eq!(out.len(), 9);
        assert!((out[0] - 2.0).abs() < 1e-6 && out[1].abs() < 1e-6, "{out:?}");
        out.clear();
        term.write(&s, &[est(1.0)], &mut out);
        assert_eq!(out, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0], "the release's mask values");
    }

    #[test]
    fn the_position_term_writes_three_values_and_zeros_without_an_estimate() {
        let term = ObjectPositionObservation::new("target", 1);
        assert_eq!(term.schema().dim(), 3);
        let s = resting_snapshot();
        let est = |x: f32| {
            estimate_in_base(
                &s,
                &Pose::new(s.base.pos + Vec3::new(x, 0.5, -0.1), Quat::identity()),
                EstimateState::Coarse,
                0.0,
            )
        };
        let mut out = Vec::new();
        term.write(&s, &[est(1.0), est(4.0)], &mut out);
        let want = [4.0, 0.5, -0.1];
        assert!(out.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-5), "{out:?}");
        out.clear();
        term.write(&s, &[est(1.0)], &mut out);
        assert_eq!(out, [0.0, 0.0, 0.0]);
    }
}
