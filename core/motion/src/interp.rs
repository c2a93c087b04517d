//! Interpolation between frames: linear for vectors, slerp or nlerp (with sign alignment) for
//! quaternions, wrapped linear for angles.

use physhsi_math::{Quat, wrap_angle};

/// How quaternions are interpolated between frames.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum QuatInterp {
    /// Spherical linear interpolation (constant angular rate; the paper's intent).
    #[default]
    Slerp,
    /// Normalised linear interpolation of the components, as the release does.
    Nlerp,
}

/// `a + (b − a)·t`.
#[inline]
pub fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// Interpolates `a[k]`..`b[k]` into `out[k]`.
#[inline]
pub fn lerp_slice(a: &[f32], b: &[f32], t: f32, out: &mut [f32]) {
    for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
        *o = x + (y - x) * t;
    }
}

/// Interpolates two orientations; `b` is first flipped to the hemisphere of `a` (q and −q are the
/// same rotation), so the interpolation always takes the short way.
pub fn interp_quat(a: &Quat, b: &Quat, t: f32, mode: QuatInterp) -> Quat {
    let qa = a.quaternion();
    let mut qb = *b.quaternion();
    if qa.dot(&qb) < 0.0 {
        qb = -qb;
    }
    match mode {
        QuatInterp::Nlerp => Quat::new_normalize(qa.lerp(&qb, t)),
        QuatInterp::Slerp => {
            let ub = Quat::new_unchecked(qb);
            a.try_slerp(&ub, t, 1e-6).unwrap_or_else(|| Quat::new_normalize(qa.lerp(&qb, t)))
        }
    }
}

/// Interpolates an angle along the shorter way (`a + wrap(b − a)·t`), wrapped to (−π, π].
pub fn lerp_angle(a: f32, b: f32, t: f32) -> f32 {
    wrap_angle(a + wrap_angle(b - a) * t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn lerp_hand_values() {
        assert_eq!(lerp(1.0, 3.0, 0.25), 1.5);
        let mut out = [0.0; 2];
        lerp_slice(&[0.0, 10.0], &[4.0, 0.0], 0.5, &mut out);
        assert_eq!(out, [2.0, 5.0]);
    }

    #[test]
    fn slerp_of_a_yaw_is_the_half_angle_even_across_the_sign_flip() {
        let a = Quat::from_axis_angle(&Vector3::z_axis(), 0.2);
        let b = Quat::from_axis_angle(&Vector3::z_axis(), 1.0);
        // −b is the same rotation; without sign alignment the lerp would go the long way.
        let b_flipped = Quat::new_unchecked(-*b.quaternion());
        for mode in [QuatInterp::Slerp, QuatInterp::Nlerp] {
            let m = interp_quat(&a, &b_flipped, 0.5, mode);
            assert!((m.angle() - 0.6).abs() < 1e-5, "{mode:?}: {}", m.angle());
        }
        // Slerp keeps a constant rate: a quarter of the way is 0.2 + 0.2 rad.
        let q = interp_quat(&a, &b, 0.25, QuatInterp::Slerp);
        assert!((q.angle() - 0.4).abs() < 1e-5);
        // Nlerp does not (for a 2.4 rad step the quarter point is visibly off).
        let c = Quat::from_axis_angle(&Vector3::z_axis(), 2.6);
        let n = interp_quat(&a, &c, 0.25, QuatInterp::Nlerp);
        let s = interp_quat(&a, &c, 0.25, QuatInterp::Slerp);
        assert!((s.angle() - 0.8).abs() < 1e-5);
        assert!((n.angle() - 0.8).abs() > 0.02, "nlerp {}", n.angle());
    }

    #[test]
    fn angle_lerp_goes_the_short_way() {
        let pi = std::f32::consts::PI;
        let m = lerp_angle(pi - 0.1, -pi + 0.1, 0.5);
        assert!((m.abs() - pi).abs() < 1e-5, "{m}");
        assert!((lerp_angle(0.1, 0.3, 0.5) - 0.2).abs() < 1e-6);
    }
}
