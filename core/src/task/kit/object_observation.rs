//! The object-pose observation term of the chair, bed and box tasks: one scene object's
//! position (3) and tan-norm rotation (6) in the pelvis frame, from its estimate (masked in
//! training, perception on the robot; see [`crate::task::object_observation`]), and the
//! position-only term of a goal point. Each term declares its object with the mask it is seen
//! through in training ([`Observation::objects`]).

use crate::task::{
    MaskFactory, ObjectEstimate, ObsSchema, Observation, ObservedObject, Snapshot, masked_object_observation,
    object_observation,
};

/// Position and rotation of scene object `name`, named `<name>_pos` and `<name>_rot6d`.
#[derive(Clone)]
pub struct ObjectPoseObservation {
    object: ObservedObject,
}

impl ObjectPoseObservation {
    /// The term for scene object `name`, seen in training through the masks `mask` makes.
    pub fn new(name: &str, mask: MaskFactory) -> Self {
        Self { object: ObservedObject::new(name, mask) }
    }
}

impl Observation for ObjectPoseObservation {
    fn schema(&self) -> ObsSchema {
        let name = &self.object.name;
        ObsSchema::new([(format!("{name}_pos"), 3), (format!("{name}_rot6d"), 6)])
    }

    fn objects(&self) -> Vec<ObservedObject> {
        vec![self.object.clone()]
    }

    fn write(&self, _s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
        match objects.first() {
            Some(est) => out.extend_from_slice(&object_observation(est)),
            // The env reports no estimate for the object: what a masked one reads as.
            None => out.extend_from_slice(&masked_object_observation()),
        }
    }
}

/// Position only (3, named `<name>_pos`) of scene object `name` in the pelvis frame: a goal
/// point such as stand-up's target marker, whose orientation means nothing. A masked or missing
/// estimate reads as 0, as the release's masked positions do.
#[derive(Clone)]
pub struct ObjectPositionObservation {
    object: ObservedObject,
}

impl ObjectPositionObservation {
    /// The term for scene object `name`, seen in training through the masks `mask` makes.
    pub fn new(name: &str, mask: MaskFactory) -> Self {
        Self { object: ObservedObject::new(name, mask) }
    }
}

impl Observation for ObjectPositionObservation {
    fn schema(&self) -> ObsSchema {
        ObsSchema::new([(format!("{}_pos", self.object.name), 3)])
    }

    fn objects(&self) -> Vec<ObservedObject> {
        vec![self.object.clone()]
    }

    fn write(&self, _s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
        let full = objects.first().map_or_else(masked_object_observation, object_observation);
        out.extend_from_slice(&full[..3]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::kit::object_mask::{ObjectMaskConfig, StaticObjectMask};
    use crate::task::test_support::resting_snapshot;
    use crate::task::{EstimateState, Pose, estimate_in_base};
    use physhsi_math::{Quat, Vec3};

    fn mask() -> MaskFactory {
        StaticObjectMask::factory(ObjectMaskConfig::paper())
    }

    #[test]
    fn it_writes_its_estimate_in_the_pelvis_frame_and_the_mask_values_without_one() {
        let term = ObjectPoseObservation::new("bed", mask());
        let objects: Vec<_> = term.objects().into_iter().map(|o| o.name).collect();
        assert_eq!(objects, ["bed"]);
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
        term.write(&s, &[est(2.0)], &mut out);
        assert_eq!(out.len(), 9);
        assert!((out[0] - 2.0).abs() < 1e-6 && out[1].abs() < 1e-6, "{out:?}");
        out.clear();
        term.write(&s, &[], &mut out);
        assert_eq!(out, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0], "the release's mask values");
    }

    #[test]
    fn the_position_term_writes_three_values_and_zeros_without_an_estimate() {
        let term = ObjectPositionObservation::new("target", mask());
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
        term.write(&s, &[est(4.0)], &mut out);
        let want = [4.0, 0.5, -0.1];
        assert!(out.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-5), "{out:?}");
        out.clear();
        term.write(&s, &[], &mut out);
        assert_eq!(out, [0.0, 0.0, 0.0]);
    }
}
