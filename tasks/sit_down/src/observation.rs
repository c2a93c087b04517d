//! The sit_down task observation: the chair's position (3) and tan-norm rotation (6) in the
//! pelvis frame, read from the chair's estimate (masked in training, perception on the robot).

use physhsi_core::task::{ObjectEstimate, ObsSchema, Observation, Snapshot, object_observation};

/// The 9-D chair observation.
#[derive(Debug, Clone, Copy, Default)]
pub struct ChairObservation;

impl Observation for ChairObservation {
    fn schema(&self) -> ObsSchema {
        ObsSchema::new([("chair_pos", 3), ("chair_rot6d", 6)])
    }

    fn write(&self, _s: &Snapshot, objects: &[ObjectEstimate], out: &mut Vec<f32>) {
        match objects.first() {
            Some(est) => out.extend_from_slice(&object_observation(est)),
            None => out.extend_from_slice(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
        }
    }
}
