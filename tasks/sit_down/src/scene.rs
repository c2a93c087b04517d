//! Placing the chair: a thin static platform whose top surface is the seat.

use crate::config::SceneConfig;
use physhsi_core::task::kit::random::uniform;
use physhsi_math::{Quat, Vec3};
use rand::Rng;

/// A chair placement: seat-surface centre, heading, seat size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChairPlacement {
    /// Centre of the seat surface (world).
    pub seat: Vec3,
    /// Heading of the chair's +x axis (the direction a seated robot faces).
    pub yaw: f32,
    /// Seat length (x) and width (y).
    pub size: [f32; 2],
}

impl ChairPlacement {
    /// Half extents of the platform box.
    pub fn half_extents(&self, thickness: f32) -> Vec3 {
        Vec3::new(0.5 * self.size[0], 0.5 * self.size[1], 0.5 * thickness)
    }

    /// Centre of the platform box (half a thickness below the seat surface).
    pub fn box_centre(&self, thickness: f32) -> Vec3 {
        self.seat - Vec3::new(0.0, 0.0, 0.5 * thickness)
    }

    /// Orientation of the platform.
    pub fn rotation(&self) -> Quat {
        Quat::from_axis_angle(&nalgebra::Vector3::z_axis(), self.yaw)
    }
}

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

    #[test]
    fn the_box_top_is_the_seat() {
        let c = ChairPlacement { seat: Vec3::new(0.0, 0.0, 0.45), yaw: 0.0, size: [0.4, 0.5] };
        let top = c.box_centre(0.02).z + c.half_extents(0.02).z;
        assert!((top - 0.45).abs() < 1e-6);
    }
}
