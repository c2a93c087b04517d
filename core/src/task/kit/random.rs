//! Random draws shared by scene randomization and perception models.

use physhsi_math::{Quat, Vec3};
use rand::Rng;

/// A uniform range `[lo, hi]`, as config files write it.
pub type Range = [f32; 2];

/// A draw from U(lo, hi); `lo` (and no draw) when the range is empty.
pub fn uniform(rng: &mut (impl Rng + ?Sized), [lo, hi]: Range) -> f32 {
    if hi > lo { rng.random_range(lo..=hi) } else { lo }
}

/// A draw from U(−half, half); 0 (and no draw) when `half` is not positive.
pub fn symmetric(rng: &mut (impl Rng + ?Sized), half: f32) -> f32 {
    if half > 0.0 { rng.random_range(-half..=half) } else { 0.0 }
}

/// A rotation by an angle U(±`max_deg`) about a random axis: components U(−1, 1), or U(0, 1)
/// with `positive_octant` (the release's draw, spec §2.5). Identity for a degenerate axis.
pub fn random_rotation(rng: &mut (impl Rng + ?Sized), max_deg: f32, positive_octant: bool) -> Quat {
    let angle = symmetric(rng, max_deg.to_radians());
    let mut axis = Vec3::new(rng.random::<f32>(), rng.random::<f32>(), rng.random::<f32>());
    if !positive_octant {
        axis = axis.map(|c| 2.0 * c - 1.0);
    }
    match nalgebra::Unit::try_new(axis, 1e-6) {
        Some(axis) => Quat::from_axis_angle(&axis, angle),
        None => Quat::identity(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn draws_stay_in_their_ranges_and_empty_ranges_draw_nothing() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..500 {
            assert!((0.2..=0.5).contains(&uniform(&mut rng, [0.2, 0.5])));
            assert!(symmetric(&mut rng, 0.1).abs() <= 0.1);
            assert!(random_rotation(&mut rng, 5.0, false).angle() <= 5f32.to_radians() + 1e-6);
        }
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let b = a.clone();
        assert_eq!(uniform(&mut a, [0.3, 0.3]), 0.3);
        assert_eq!(symmetric(&mut a, 0.0), 0.0);
        assert_eq!(a, b, "an empty range consumes no randomness");
    }

    #[test]
    fn positive_octant_axes_have_no_negative_component() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..200 {
            let q = random_rotation(&mut rng, 5.0, true);
            if let Some(axis) = q.axis() {
                // The axis flips with the angle's sign: all components share one sign.
                let signs = axis.iter().filter(|c| **c < -1e-6).count();
                assert!(signs == 0 || signs == 3, "{axis:?}");
            }
        }
    }
}
