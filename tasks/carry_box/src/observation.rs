//! The carry_box task observation (15 values, paper appendix "Task Observations"; spec §2.4):
//! the box's position (3) and tan-norm rotation (6) in the pelvis frame from its estimate, its
//! size (3, exact: the user gives it), and the goal's position (3) from its noisy estimate. The
//! release's order (position, rotation, size, goal; the paper lists the size first).
//!
//! Once the box sits on the goal (the release's `success_buf`, [`ObservationFlag`]), all 15
//! values read −1, so the policy knows it is done.

use crate::scene::{BOX, GOAL, box_upright, goal};
use physhsi_core::task::{
    MaskFactory, ObjectEstimate, ObsSchema, Observation, ObservedObject, Snapshot, masked_object_observation,
    object_observation,
};
use serde::{Deserialize, Serialize};

/// When the observation reads "done" (−1): the box within `distance` (3-D) of the goal and
/// upright within `max_tilt` (release: 0.05 m and 0.1 in training; spec §9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationFlag {
    /// Box–goal distance (m).
    pub distance: f32,
    /// Horizontal part of gravity in the box frame.
    pub max_tilt: f32,
}

impl ObservationFlag {
    /// The release's training thresholds.
    pub fn release() -> Self {
        Self { distance: 0.05, max_tilt: 0.1 }
    }

    /// Whether the box of `s` sits on its goal.
    pub fn placed(&self, s: &Snapshot) -> bool {
        match (box_upright(s, self.max_tilt), goal(s)) {
            (Some((pos, upright)), Some(g)) => upright && (pos - g).norm() < self.distance,
            _ => false,
        }
    }
}

/// The 15-D box-and-goal term.
pub struct BoxTaskObservation {
    box_object: ObservedObject,
    goal_object: ObservedObject,
    flag: ObservationFlag,
}

impl BoxTaskObservation {
    /// The term, the box seen through `box_mask`'s masks, the goal through `goal_mask`'s.
    pub fn new(box_mask: MaskFactory, goal_mask: MaskFactory, flag: ObservationFlag) -> Self {
        Self {
            box_object: ObservedObject::new(BOX, box_mask),
            goal_object: ObservedObject::new(GOAL, goal_mask),
            flag,
        }
    }
}

impl Observation for BoxTaskObservation {
    fn schema(&self) -> ObsSchema {
        ObsSchema::new([("box_pos", 3), ("box_rot6d", 6), ("box_size", 3), ("goal_pos", 3)])
    }

    fn objects(&self) -> Vec<ObservedObject> {
        vec![self.box_object.clone(), self.goal_object.clone()]
    }

    fn write(&self, s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
        if self.flag.placed(s) {
            out.extend_from_slice(&[-1.0; 15]);
            return;
        }
        let pose = objects.first().map_or_else(masked_object_observation, object_observation);
        out.extend_from_slice(&pose);
        let size = s.object(BOX).map_or([0.0; 3], |b| (2.0 * b.half_extents).into());
        out.extend_from_slice(&size);
        let goal = objects.get(1).map_or_else(masked_object_observation, object_observation);
        out.extend_from_slice(&goal[..3]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_scene;
    use physhsi_core::task::kit::object_mask::{ObjectMaskConfig, StaticObjectMask};
    use physhsi_core::task::test_support::resting_snapshot;
    use physhsi_core::task::{EstimateState, Pose, estimate_in_base};
    use physhsi_math::{Quat, Vec3};

    fn term() -> BoxTaskObservation {
        let m = StaticObjectMask::factory(ObjectMaskConfig::paper());
        BoxTaskObservation::new(m.clone(), m, ObservationFlag::release())
    }

    fn fine(s: &Snapshot, name: &str) -> ObjectEstimate {
        estimate_in_base(s, &s.object(name).unwrap().pose, EstimateState::Fine, 0.0)
    }

    #[test]
    fn it_writes_box_pose_size_and_goal_in_the_pelvis_frame_and_minus_one_once_placed() {
        let t = term();
        assert_eq!(t.schema().dim(), 15);
        let names: Vec<_> = t.objects().into_iter().map(|o| o.name).collect();
        assert_eq!(names, [BOX, GOAL]);
        // Pelvis at (0, 0, 0.75) facing +x; box 1 m ahead at 0.3 m, goal at (2, 1, 0.4).
        let s = test_scene(resting_snapshot(), Vec3::new(1.0, 0.0, 0.3), Vec3::new(2.0, 1.0, 0.4));
        let mut out = Vec::new();
        t.write(&s, &[fine(&s, BOX), fine(&s, GOAL)], &mut out);
        let z = 0.3 - s.base.pos.z;
        let want = [1.0, 0.0, z, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.3, 0.3, 0.25, 2.0, 1.0, 0.4 - s.base.pos.z];
        assert!(out.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-5), "{out:?}");
        // A masked box reads as the release's mask values; size and goal stay.
        out.clear();
        let masked =
            estimate_in_base(&s, &Pose::new(Vec3::zeros(), Quat::identity()), EstimateState::Masked, 0.0);
        t.write(&s, &[masked, fine(&s, GOAL)], &mut out);
        assert_eq!(&out[..9], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert!((out[9] - 0.3).abs() < 1e-6);
        // The box on its goal: all −1.
        let placed = test_scene(resting_snapshot(), Vec3::new(2.0, 1.0, 0.43), Vec3::new(2.0, 1.0, 0.4));
        out.clear();
        t.write(&placed, &[fine(&placed, BOX), fine(&placed, GOAL)], &mut out);
        assert_eq!(out, [-1.0; 15]);
    }
}
