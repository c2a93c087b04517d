//! Masks: what the policy is allowed to know about a scene object.
//!
//! On the robot the object pose comes from the perception crate's coarse-to-fine estimator as an
//! [`ObjectEstimate`] (coarse, fine, propagated or masked). In training a task's [`Mask`] turns
//! the simulator's true pose into the same kind of estimate — coarse offsets far away, noise,
//! masking when a dynamic object is out of view — so the observation code that reads an
//! [`ObjectEstimate`] is one implementation for both.

use super::{Pose, Snapshot};
use physhsi_math::{Quat, Vec3};
pub use physhsi_perception::estimator::{EstimateState, ObjectEstimate};

/// Turns a true object pose into what the policy perceives (training-time perception model).
pub trait Mask: Send {
    /// Starts an episode: resamples per-episode offsets and forgets what was seen.
    fn reset(&mut self, rng: &mut dyn rand::RngCore);
    /// The estimate the policy gets this step for an object whose true world pose is `truth`.
    fn perceive(&mut self, s: &Snapshot, truth: &Pose, rng: &mut dyn rand::RngCore) -> ObjectEstimate;
}

/// The estimate of an object at world pose `world`, seen from the pelvis of `s`.
pub fn estimate_in_base(s: &Snapshot, world: &Pose, state: EstimateState, age: f64) -> ObjectEstimate {
    let pos = s.base.to_local(&world.pos);
    let rot: Quat = s.base.rot.inverse() * world.rot;
    ObjectEstimate {
        pose: nalgebra::Isometry3::from_parts(nalgebra::Translation3::from(pos), rot),
        state,
        age,
    }
}

/// Position (3) and tan-norm rotation (6) of an estimate in the base frame: the 9-D object
/// observation of the chair and bed tasks. A masked estimate gives the release's mask values
/// (position 0, rotation 6D [1, 0, 0, 0, 0, 1]).
pub fn object_observation(est: &ObjectEstimate) -> [f32; 9] {
    match est.state {
        EstimateState::Masked => masked_object_observation(),
        _ => pose_observation(&est.pose.translation.vector, &est.pose.rotation),
    }
}

/// The 9-D object observation of an object the policy cannot see (masked, or not reported):
/// position 0 and the identity rotation.
pub fn masked_object_observation() -> [f32; 9] {
    pose_observation(&Vec3::zeros(), &Quat::identity())
}

fn pose_observation(pos: &Vec3, rot: &Quat) -> [f32; 9] {
    let r6 = physhsi_math::tan_norm_6d(rot);
    [pos.x, pos.y, pos.z, r6[0], r6[1], r6[2], r6[3], r6[4], r6[5]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::test_support::resting_snapshot;
    use nalgebra::{UnitQuaternion, Vector3};

    #[test]
    fn an_object_ahead_of_a_turned_robot_is_seen_ahead() {
        let mut s = resting_snapshot();
        s.base.rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::FRAC_PI_2);
        // Robot faces world +y; an object 2 m along world +y, also turned by 90°.
        let world = Pose::new(s.base.pos + Vec3::new(0.0, 2.0, -0.3), s.base.rot);
        let obs = object_observation(&estimate_in_base(&s, &world, EstimateState::Fine, 0.0));
        let want = [2.0, 0.0, -0.3, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        for (a, b) in obs.iter().zip(want) {
            assert!((a - b).abs() < 1e-5, "{obs:?}");
        }
    }

    #[test]
    fn a_masked_estimate_reads_as_the_release_mask_values() {
        let s = resting_snapshot();
        let world = Pose::new(Vec3::new(1.0, 1.0, 1.0), Quat::identity());
        let obs = object_observation(&estimate_in_base(&s, &world, EstimateState::Masked, 0.0));
        assert_eq!(obs, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    }
}
