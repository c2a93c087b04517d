//! Placing the chair: a thin static platform whose top surface is the seat.

use crate::config::SceneConfig;
use physhsi_core::task::kit::random::uniform;
use physhsi_math::Vec3;
use rand::Rng;

/// A chair placement: seat-surface centre, heading, seat size (the kit's thin platform).
pub use physhsi_core::task::kit::placement::PlatformPlacement as ChairPlacement;

/// Draws a seat size for `cfg`.
pub fn random_size(cfg: &SceneConfig, rng: &mut impl Rng) -> [f32; 2] {
    [uniform(rng, cfg.size), uniform(rng, cfg.size)]
}

/// A chair anywhere in the task space around the pelvis at `pelvis_xy`, its +x roughly facing the
/// robot (within ±`yaw_spread`), at least `min_distance` away.
pub fn random_chair(cfg: &SceneConfig, pelvis_xy: [f32; 2], rng: &mut impl Rng) -> ChairPlacement {
    let (dx, dy, yaw) = cfg.around_robot().draw(rng);
    ChairPlacement {
        seat: Vec3::new(pelvis_xy[0] + dx, pelvis_xy[1] + dy, uniform(rng, cfg.height)),
        yaw,
        size: random_size(cfg, rng),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SitDownConfig;
    use physhsi_core::Profile;
    use physhsi_math::wrap_angle;
    use rand::SeedableRng;

    #[test]
    fn random_chairs_respect_the_paper_ranges_and_face_the_robot() {
        let cfg = SitDownConfig::for_profile(Profile::Paper).scene;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..500 {
            let c = random_chair(&cfg, [1.0, -2.0], &mut rng);
            let (dx, dy) = (c.seat.x - 1.0, c.seat.y + 2.0);
            assert!((-5.0..=5.0).contains(&dx) && (-5.0..=5.0).contains(&dy));
            assert!(dx.hypot(dy) >= 0.5);
            assert!((0.2..=0.5).contains(&c.seat.z));
            assert!(c.size.iter().all(|s| (0.3..=0.6).contains(s)));
            let facing = wrap_angle(c.yaw - (-dy).atan2(-dx));
            assert!(facing.abs() <= cfg.yaw_spread + 1e-5);
        }
    }
}
