//! The one place where rapier's glam types meet the project's nalgebra types.
//!
//! rapier 0.36 exposes `glam` vectors and quaternions; the public API of this crate (and the rest of
//! the project) uses nalgebra `f32` types from `physhsi-math`. Converting component by component
//! keeps the two libraries' versions independent.

use physhsi_math::{Quat, Vec3};
use rapier3d::math::{Pose, Rotation, Vector};

/// nalgebra vector from a rapier vector.
pub(crate) fn vec_na(v: Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// rapier vector from a nalgebra vector.
pub(crate) fn vec_rp(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// nalgebra unit quaternion from a rapier rotation.
pub(crate) fn quat_na(q: Rotation) -> Quat {
    Quat::new_unchecked(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
}

/// rapier rotation from a nalgebra unit quaternion.
pub(crate) fn quat_rp(q: &Quat) -> Rotation {
    let c = q.quaternion().coords;
    Rotation::from_xyzw(c.x, c.y, c.z, c.w)
}

/// rapier pose from a nalgebra position and orientation.
pub(crate) fn pose_rp(pos: &Vec3, rot: &Quat) -> Pose {
    Pose::from_parts(vec_rp(pos), quat_rp(rot))
}

/// nalgebra position and orientation from a rapier pose.
pub(crate) fn pose_na(p: &Pose) -> (Vec3, Quat) {
    (vec_na(p.translation), quat_na(p.rotation))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_round_trip_keeps_the_rotation() {
        let q = Quat::from_euler_angles(0.3, -0.7, 1.9);
        let back = quat_na(quat_rp(&q));
        assert!(q.angle_to(&back) < 1e-6);
        let v = Vec3::new(0.2, -1.0, 0.5);
        let rotated_rp = vec_na(quat_rp(&q) * vec_rp(&v));
        assert!((q * v - rotated_rp).norm() < 1e-6);
    }
}
