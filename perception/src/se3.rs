//! Rigid transforms in the paper's notation.
//!
//! `T_a^b` is the pose of frame `b` expressed in frame `a`: it maps coordinates in `b` to
//! coordinates in `a` (`p_a = T_a^b · p_b`), so poses chain as `T_a^c = T_a^b · T_b^c`. The
//! frames used by the estimator are `b_0` (the base at start), `b_t` (the base now), `c_t` (the
//! camera's optical frame now) and `o_t` (the object now). All types are nalgebra f32
//! isometries; rotations follow `physhsi-math` (unit quaternions).

use crate::error::PerceptionError;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// A rigid transform `T_a^b` (pose of frame `b` in frame `a`).
pub type Pose = Isometry3<f32>;

/// `f_T(p, R)`: the transform with translation `p` and rotation `R`.
pub fn pose_from(position: Vector3<f32>, rotation: UnitQuaternion<f32>) -> Pose {
    Isometry3::from_parts(Translation3::from(position), rotation)
}

/// `f_T⁻¹(T)`: the translation and rotation of a transform.
pub fn pose_parts(pose: &Pose) -> (Vector3<f32>, UnitQuaternion<f32>) {
    (pose.translation.vector, pose.rotation)
}

/// `T_a^b` from two poses given in a common frame `w`: `(T_w^a)⁻¹ · T_w^b`.
pub fn relative(a_in_w: &Pose, b_in_w: &Pose) -> Pose {
    a_in_w.inv_mul(b_in_w)
}

/// Paper eq. (2), coarse propagation: `T_{b_t}^{o_t} = (T_{b_0}^{b_t})⁻¹ · T_{b_0}^{o_0}`, the
/// object pose given in the start frame, seen from the current base (odometry `T_{b_0}^{b_t}`).
pub fn propagate_coarse(base_t_in_base_0: &Pose, object_in_base_0: &Pose) -> Pose {
    relative(base_t_in_base_0, object_in_base_0)
}

/// Paper eq. (3), fine propagation after a detection loss:
/// `T_{b_t}^{o_t} = (T_{b_t'}^{b_t})⁻¹ · T_{b_t'}^{c_t'} · T_{c_t'}^{o_t'}`, where `t'` is the time
/// of the last detection, `T_{b_t'}^{c_t'}` the camera pose from forward kinematics at `t'` and
/// `T_{b_t'}^{b_t}` the odometry from `t'` to now.
pub fn propagate_fine(
    base_t_in_base_tp: &Pose,
    camera_tp_in_base_tp: &Pose,
    object_in_camera_tp: &Pose,
) -> Pose {
    relative(base_t_in_base_tp, &(camera_tp_in_base_tp * object_in_camera_tp))
}

/// Whether every entry of the transform is finite.
pub fn is_finite(pose: &Pose) -> bool {
    pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.coords.iter().all(|v| v.is_finite())
}

/// Returns the pose unchanged if it is finite, else an error naming `what`.
pub fn require_finite(what: &'static str, pose: &Pose) -> Result<Pose, PerceptionError> {
    if is_finite(pose) {
        Ok(*pose)
    } else {
        Err(PerceptionError::NonFinitePose {
            what,
            value: format!(
                "translation {:?}, rotation (x, y, z, w) {:?}",
                pose.translation.vector.as_slice(),
                pose.rotation.coords.as_slice()
            ),
        })
    }
}

/// Distance between the translations of two poses (metres).
pub fn position_error(a: &Pose, b: &Pose) -> f32 {
    (a.translation.vector - b.translation.vector).norm()
}

/// Angle of the rotation between two poses (radians, in [0, π]).
pub fn rotation_error(a: &Pose, b: &Pose) -> f32 {
    a.rotation.angle_to(&b.rotation)
}

/// Interpolates between two poses: linear in translation, spherical in rotation (`s` in [0, 1]).
pub fn interpolate(a: &Pose, b: &Pose, s: f32) -> Pose {
    let p = a.translation.vector.lerp(&b.translation.vector, s);
    let r = a.rotation.slerp(&b.rotation, s);
    pose_from(p, r)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Random poses within ±10 m and any rotation.
    pub(crate) fn pose_strategy() -> impl Strategy<Value = Pose> {
        (
            (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0),
            (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0),
        )
            .prop_filter("non-degenerate quaternion", |(_, (x, y, z, w))| {
                x * x + y * y + z * z + w * w > 0.05
            })
            .prop_map(|((px, py, pz), (x, y, z, w))| {
                pose_from(Vector3::new(px, py, pz), physhsi_math::quat_from_xyzw([x, y, z, w]))
            })
    }

    fn close(a: &Pose, b: &Pose) -> bool {
        position_error(a, b) < 2e-4 && rotation_error(a, b) < 2e-3
    }

    #[test]
    fn parts_round_trip_and_known_composition() {
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::FRAC_PI_2);
        let a = pose_from(Vector3::new(1.0, 0.0, 0.0), yaw);
        // A point 1 m ahead of frame a (its x axis = world y) sits at (1, 1, 0).
        let p = a * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((p.coords - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-6);
        let (t, r) = pose_parts(&a);
        assert_eq!(t, Vector3::new(1.0, 0.0, 0.0));
        assert!(r.angle_to(&yaw) < 1e-6);
    }

    #[test]
    fn non_finite_pose_is_rejected_with_its_name() {
        let bad = pose_from(Vector3::new(f32::NAN, 0.0, 0.0), UnitQuaternion::identity());
        let err = require_finite("odometry pose", &bad).unwrap_err().to_string();
        assert!(err.contains("odometry pose") && err.contains("NaN"), "{err}");
        assert!(require_finite("ok", &Pose::identity()).is_ok());
    }

    proptest! {
        #[test]
        fn composition_is_associative(a in pose_strategy(), b in pose_strategy(), c in pose_strategy()) {
            prop_assert!(close(&((a * b) * c), &(a * (b * c))));
        }

        #[test]
        fn inverse_cancels(a in pose_strategy()) {
            prop_assert!(close(&(a * a.inverse()), &Pose::identity()));
            prop_assert!(close(&relative(&a, &a), &Pose::identity()));
        }

        #[test]
        fn relative_undoes_composition(a in pose_strategy(), x in pose_strategy()) {
            prop_assert!(close(&relative(&a, &(a * x)), &x));
        }

        #[test]
        fn coarse_propagation_with_exact_odometry_gives_the_true_object_pose(
            base0 in pose_strategy(), base_t in pose_strategy(), object in pose_strategy()) {
            // World poses of the base at start, the base now and a static object.
            let odom = relative(&base0, &base_t);
            let object_in_b0 = relative(&base0, &object);
            let estimate = propagate_coarse(&odom, &object_in_b0);
            prop_assert!(close(&estimate, &relative(&base_t, &object)));
        }

        #[test]
        fn fine_propagation_with_exact_odometry_gives_the_true_object_pose(
            base_tp in pose_strategy(), cam_in_base in pose_strategy(),
            base_t in pose_strategy(), object in pose_strategy()) {
            let camera_world = base_tp * cam_in_base;
            let object_in_camera = relative(&camera_world, &object);
            let odom = relative(&base_tp, &base_t);
            let estimate = propagate_fine(&odom, &cam_in_base, &object_in_camera);
            prop_assert!(close(&estimate, &relative(&base_t, &object)));
        }

        #[test]
        fn fine_propagation_without_motion_is_forward_kinematics_times_detection(
            cam in pose_strategy(), det in pose_strategy()) {
            prop_assert!(close(&propagate_fine(&Pose::identity(), &cam, &det), &(cam * det)));
        }

        #[test]
        fn interpolation_hits_both_ends(a in pose_strategy(), b in pose_strategy()) {
            prop_assert!(close(&interpolate(&a, &b, 0.0), &a));
            prop_assert!(close(&interpolate(&a, &b, 1.0), &b));
        }
    }
}
