//! The rotation and frame conventions of the project, decided once and tested once.
//!
//! World frame: z up, metres, radians. Base frame: the pelvis. The released data stores
//! quaternions as (x, y, z, w); nalgebra's constructor takes w first — [`quat_from_xyzw`] and
//! [`quat_to_xyzw`] are the only places that convert. Rotations in observations use the paper's
//! 6-D "tan-norm" encoding ([`tan_norm_6d`]: first and third columns of the rotation matrix).
//! Every function here is used identically by training (simulated state), the motion library
//! (reference data) and deployment (robot state), so the three cannot drift apart.

use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};

/// Unit quaternion in f32, the type used for every robot and object orientation.
pub type Quat = UnitQuaternion<f32>;
/// 3-vector in f32.
pub type Vec3 = Vector3<f32>;

/// Builds a unit quaternion from the release's (x, y, z, w) storage order, normalising it.
pub fn quat_from_xyzw(xyzw: [f32; 4]) -> Quat {
    let [x, y, z, w] = xyzw;
    UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
}

/// Writes a unit quaternion in the release's (x, y, z, w) storage order.
pub fn quat_to_xyzw(q: &Quat) -> [f32; 4] {
    let c = q.quaternion().coords; // nalgebra stores (i, j, k, w)
    [c.x, c.y, c.z, c.w]
}

/// The 6-D "tan-norm" rotation encoding: `[R·x̂, R·ẑ]`, the first and third columns of the
/// rotation matrix, as in the paper and the release.
pub fn tan_norm_6d(q: &Quat) -> [f32; 6] {
    let r = q.to_rotation_matrix();
    let m = r.matrix();
    [m[(0, 0)], m[(1, 0)], m[(2, 0)], m[(0, 2)], m[(1, 2)], m[(2, 2)]]
}

/// Recovers the rotation from its tan-norm encoding (Gram–Schmidt on the two columns), so that
/// encodings that went through noise still give a proper rotation.
pub fn rotation_from_tan_norm(v: &[f32; 6]) -> Quat {
    let x = Vec3::new(v[0], v[1], v[2]).normalize();
    let z_raw = Vec3::new(v[3], v[4], v[5]);
    let z = (z_raw - x * x.dot(&z_raw)).normalize();
    let y = z.cross(&x);
    let rot = Rotation3::from_basis_unchecked(&[x, y, z]);
    UnitQuaternion::from_rotation_matrix(&rot)
}

/// Gravity direction (0, 0, −1) expressed in the frame of orientation `q`.
pub fn projected_gravity(q: &Quat) -> Vec3 {
    q.inverse_transform_vector(&Vec3::new(0.0, 0.0, -1.0))
}

/// Heading (yaw about world z) of orientation `q`: the angle of its rotated x axis in the
/// horizontal plane.
pub fn heading(q: &Quat) -> f32 {
    let x = q.transform_vector(&Vec3::x());
    x.y.atan2(x.x)
}

/// The pure-yaw rotation with the heading of `q`.
pub fn heading_quat(q: &Quat) -> Quat {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading(q))
}

/// `q` with its heading removed (`heading_quat(q)⁻¹ · q`): what the discriminator sees of the
/// root orientation, invariant to the direction the robot faces.
pub fn remove_heading(q: &Quat) -> Quat {
    heading_quat(q).inverse() * q
}

/// Roll, pitch, yaw of `q` in the x-y-z (extrinsic) convention that Isaac Gym's
/// `get_euler_xyz` uses, each in (−π, π]. The release's termination tests read these.
pub fn euler_xyz(q: &Quat) -> (f32, f32, f32) {
    let c = q.quaternion().coords;
    let (x, y, z, w) = (c.x, c.y, c.z, c.w);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let sinp = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0);
    let pitch = sinp.asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    (roll, pitch, yaw)
}

/// A world point expressed in the frame with origin `base_pos` and orientation `base_rot`.
pub fn to_local(base_pos: &Vec3, base_rot: &Quat, world_point: &Vec3) -> Vec3 {
    base_rot.inverse_transform_vector(&(world_point - base_pos))
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    let two_pi = std::f32::consts::TAU;
    let mut r = (a + std::f32::consts::PI).rem_euclid(two_pi) - std::f32::consts::PI;
    if r <= -std::f32::consts::PI {
        r += two_pi;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f32::consts::FRAC_PI_2;

    #[test]
    fn xyzw_of_yaw_180_matches_the_release_default_root() {
        // The release's default root quaternion (x, y, z, w) = (0, 0, 1, 0) is a yaw of 180°.
        let q = quat_from_xyzw([0.0, 0.0, 1.0, 0.0]);
        let x = q.transform_vector(&Vec3::x());
        assert!((x - Vec3::new(-1.0, 0.0, 0.0)).norm() < 1e-6);
        assert!((heading(&q).abs() - std::f32::consts::PI).abs() < 1e-6);
        assert_eq!(quat_to_xyzw(&q), [0.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn tan_norm_of_identity_and_quarter_yaw() {
        assert_eq!(tan_norm_6d(&Quat::identity()), [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2);
        let v = tan_norm_6d(&q);
        let want = [0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        for (a, b) in v.iter().zip(want) {
            assert!((a - b).abs() < 1e-6, "{v:?}");
        }
    }

    #[test]
    fn projected_gravity_of_pitched_base() {
        // Pitching nose-down by 90° puts gravity along the body's +x axis.
        let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2);
        let g = projected_gravity(&q);
        assert!((g - Vec3::new(1.0, 0.0, 0.0)).norm() < 1e-6, "{g:?}");
        assert!((projected_gravity(&Quat::identity()) - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-7);
    }

    #[test]
    fn euler_xyz_reads_single_axis_rotations() {
        let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
        let p = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -0.4);
        let y = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.1);
        assert!((euler_xyz(&r).0 - 0.3).abs() < 1e-6);
        assert!((euler_xyz(&p).1 + 0.4).abs() < 1e-6);
        assert!((euler_xyz(&y).2 - 1.1).abs() < 1e-6);
    }

    fn quat_strategy() -> impl Strategy<Value = Quat> {
        (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
            .prop_filter("non-degenerate", |(x, y, z, w)| x * x + y * y + z * z + w * w > 0.05)
            .prop_map(|(x, y, z, w)| quat_from_xyzw([x, y, z, w]))
    }

    proptest! {
        #[test]
        fn xyzw_round_trip(q in quat_strategy()) {
            let back = quat_from_xyzw(quat_to_xyzw(&q));
            prop_assert!(back.angle_to(&q) < 1e-3);
        }

        #[test]
        fn tan_norm_round_trip(q in quat_strategy()) {
            let back = rotation_from_tan_norm(&tan_norm_6d(&q));
            prop_assert!(back.angle_to(&q) < 1e-3, "angle {}", back.angle_to(&q));
        }

        #[test]
        fn heading_free_rotation_has_no_heading_and_composes_back(q in quat_strategy()) {
            let free = remove_heading(&q);
            let x = free.transform_vector(&Vec3::x());
            // Either the heading is zero or the x axis is (nearly) vertical.
            prop_assert!(heading(&free).abs() < 1e-3 || x.xy().norm() < 1e-3);
            prop_assert!((heading_quat(&q) * free).angle_to(&q) < 1e-3);
        }

        #[test]
        fn to_local_inverts_the_base_transform(q in quat_strategy(),
            px in -5.0f32..5.0, py in -5.0f32..5.0, pz in -5.0f32..5.0,
            lx in -2.0f32..2.0, ly in -2.0f32..2.0, lz in -2.0f32..2.0) {
            let base = Vec3::new(px, py, pz);
            let local = Vec3::new(lx, ly, lz);
            let world = base + q.transform_vector(&local);
            prop_assert!((to_local(&base, &q, &world) - local).norm() < 1e-4);
        }

        #[test]
        fn wrap_angle_stays_in_range_and_keeps_the_direction(a in -50.0f32..50.0) {
            let w = wrap_angle(a);
            prop_assert!(w > -std::f32::consts::PI - 1e-6 && w <= std::f32::consts::PI + 1e-6);
            prop_assert!((w.sin() - a.sin()).abs() < 1e-3 && (w.cos() - a.cos()).abs() < 1e-3);
        }
    }
}
