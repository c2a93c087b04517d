//! The training-time perception model of a static object (a chair, a bed): a coarse estimate
//! until the robot is within the episode's tag distance, then the true pose; per-episode
//! offsets and per-step noise on top.
//!
//! Coarse state (beyond the tag distance): position + per-episode offset, orientation = the world
//! identity (what a user-given coarse position carries, paper §IV-A). Fine state: the true pose.
//! Both get per-step position noise and a rotation by the per-episode offset and per-step noise
//! rotations (spec §2.5, paper table "Object Localization").

use super::random::{Range, random_rotation, symmetric, uniform};
use crate::config::{check_non_negative, check_range};
use crate::task::{EstimateState, Mask, MaskFactory, ObjectEstimate, Pose, Snapshot, estimate_in_base};
use physhsi_math::{Quat, Vec3};
use rand::RngCore;
use serde::{Deserialize, Serialize};

/// The training-time perception model of a static object (`[task.mask]`; paper "Object
/// Localization" rows, spec §2.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectMaskConfig {
    /// Per-episode distance below which the tag is read (fine estimate), U(lo, hi) (release
    /// U(0.7, 2.0); the paper gives no value and this is used for both).
    pub tag_distance: Range,
    /// Coarse estimate: per-episode position offset per horizontal axis, U(±this) (paper ±0.05,
    /// release ±0.2).
    pub coarse_offset_xy: f32,
    /// Coarse estimate: vertical offset, U(±this) (paper ±0.05, release ±0.4).
    pub coarse_offset_z: f32,
    /// Per-step position noise per axis, U(±this) (paper ±0.05, release ±0.1).
    pub position_noise: f32,
    /// Per-episode rotation offset angle, U(±this) degrees (±5).
    pub rotation_offset_deg: f32,
    /// Per-step rotation noise angle, U(±this) degrees (±5).
    pub rotation_noise_deg: f32,
    /// Draw rotation axes from the positive octant only, as the release does (spec §2.5).
    pub positive_octant_axes: bool,
}

impl ObjectMaskConfig {
    /// The paper's values (the tag distance is the release's: the paper gives none).
    pub fn paper() -> Self {
        Self {
            tag_distance: [0.7, 2.0],
            coarse_offset_xy: 0.05,
            coarse_offset_z: 0.05,
            position_noise: 0.05,
            rotation_offset_deg: 5.0,
            rotation_noise_deg: 5.0,
            positive_octant_axes: false,
        }
    }

    /// The release's values (spec §2.5).
    pub fn official() -> Self {
        Self {
            coarse_offset_xy: 0.2,
            coarse_offset_z: 0.4,
            position_noise: 0.1,
            positive_octant_axes: true,
            ..Self::paper()
        }
    }

    /// Checks the ranges and noise amplitudes; `section` is the config path of this table
    /// (e.g. `task.mask`), named in errors.
    pub fn validate(&self, section: &str) -> anyhow::Result<()> {
        check_range(&format!("{section}.tag_distance"), self.tag_distance, 0.0, 100.0)?;
        let keys = [
            ("coarse_offset_xy", self.coarse_offset_xy),
            ("coarse_offset_z", self.coarse_offset_z),
            ("position_noise", self.position_noise),
            ("rotation_offset_deg", self.rotation_offset_deg),
            ("rotation_noise_deg", self.rotation_noise_deg),
        ]
        .map(|(key, v)| (format!("{section}.{key}"), v));
        check_non_negative(keys.iter().map(|(k, v)| (k.as_str(), *v)))
    }
}

/// One episode's draws of an [`ObjectMaskConfig`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeEstimate {
    /// Below this horizontal distance the tag is read.
    pub tag_distance: f32,
    /// Offset of the coarse position.
    pub coarse_offset: Vec3,
    /// Rotation offset of every estimate.
    pub rotation_offset: Quat,
}

impl ObjectMaskConfig {
    /// Draws one episode's values: the tag distance, the coarse offset (x, y, z) and the
    /// rotation offset, in that order.
    pub fn draw_episode(&self, rng: &mut dyn RngCore) -> EpisodeEstimate {
        let tag_distance = uniform(rng, self.tag_distance);
        let coarse_offset = Vec3::new(
            symmetric(rng, self.coarse_offset_xy),
            symmetric(rng, self.coarse_offset_xy),
            symmetric(rng, self.coarse_offset_z),
        );
        let rotation_offset = random_rotation(rng, self.rotation_offset_deg, self.positive_octant_axes);
        EpisodeEstimate { tag_distance, coarse_offset, rotation_offset }
    }

    /// The coarse estimate of an object at `truth`: its position plus the episode's offset, the
    /// world identity as orientation (what a user-given coarse position carries).
    pub fn coarse_pose(&self, episode: &EpisodeEstimate, truth: &Pose) -> Pose {
        Pose::new(truth.pos + episode.coarse_offset, Quat::identity())
    }

    /// Adds one step's noise to an estimated pose: U(±position_noise) per axis, then the
    /// rotation `pose ⊗ offset ⊗ noise`.
    pub fn add_noise(&self, episode: &EpisodeEstimate, pose: &mut Pose, rng: &mut dyn RngCore) {
        let n = self.position_noise;
        pose.pos += Vec3::new(symmetric(rng, n), symmetric(rng, n), symmetric(rng, n));
        let noise = random_rotation(rng, self.rotation_noise_deg, self.positive_octant_axes);
        pose.rot = pose.rot * episode.rotation_offset * noise;
    }
}

/// Per-env mask of one static object.
#[derive(Debug, Clone)]
pub struct StaticObjectMask {
    cfg: ObjectMaskConfig,
    episode: EpisodeEstimate,
}

impl StaticObjectMask {
    /// A mask with `cfg`; call [`Mask::reset`] before use.
    pub fn new(cfg: ObjectMaskConfig) -> Self {
        let episode = EpisodeEstimate {
            tag_distance: cfg.tag_distance[0],
            coarse_offset: Vec3::zeros(),
            rotation_offset: Quat::identity(),
        };
        Self { cfg, episode }
    }

    /// Makes a fresh mask with `cfg` for every environment (an observation term's
    /// [`crate::task::ObservedObject::mask`]).
    pub fn factory(cfg: ObjectMaskConfig) -> MaskFactory {
        std::sync::Arc::new(move || Box::new(Self::new(cfg.clone())) as Box<dyn Mask>)
    }

    /// The episode's tag distance.
    pub fn tag_distance(&self) -> f32 {
        self.episode.tag_distance
    }
}

impl Mask for StaticObjectMask {
    fn reset(&mut self, rng: &mut dyn RngCore) {
        self.episode = self.cfg.draw_episode(rng);
    }

    fn perceive(&mut self, s: &Snapshot, truth: &Pose, rng: &mut dyn RngCore) -> ObjectEstimate {
        let d_xy = (truth.pos - s.base.pos).xy().norm();
        let (mut pose, state) = if d_xy >= self.episode.tag_distance {
            (self.cfg.coarse_pose(&self.episode, truth), EstimateState::Coarse)
        } else {
            (*truth, EstimateState::Fine)
        };
        self.cfg.add_noise(&self.episode, &mut pose, rng);
        estimate_in_base(s, &pose, state, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::test_support::resting_snapshot;
    use rand::SeedableRng;

    fn quiet(cfg: &ObjectMaskConfig) -> ObjectMaskConfig {
        ObjectMaskConfig {
            position_noise: 0.0,
            rotation_noise_deg: 0.0,
            rotation_offset_deg: 0.0,
            ..cfg.clone()
        }
    }

    #[test]
    fn far_chairs_are_coarse_with_identity_orientation_and_near_ones_fine() {
        let cfg = quiet(&ObjectMaskConfig::paper());
        let mut mask = StaticObjectMask::new(cfg);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        mask.reset(&mut rng);
        let s = resting_snapshot();
        let yawed = Quat::from_axis_angle(&nalgebra::Vector3::z_axis(), 1.0);
        let far = Pose::new(Vec3::new(3.0, 0.0, 0.45), yawed);
        let e = mask.perceive(&s, &far, &mut rng);
        assert_eq!(e.state, EstimateState::Coarse);
        assert!(e.pose.rotation.angle() < 1e-6, "coarse orientation is the world identity");
        assert!((e.pose.translation.vector.x - 3.0).abs() <= 0.05 + 1e-6);
        let near = Pose::new(Vec3::new(0.3, 0.0, 0.45), yawed);
        let e = mask.perceive(&s, &near, &mut rng);
        assert_eq!(e.state, EstimateState::Fine);
        assert!((e.pose.rotation.angle() - 1.0).abs() < 1e-5);
        assert!((e.pose.translation.vector - Vec3::new(0.3, 0.0, -0.35)).norm() < 1e-5);
    }

    #[test]
    fn both_profiles_validate_and_a_negative_amplitude_is_named() {
        ObjectMaskConfig::paper().validate("task.mask").unwrap();
        ObjectMaskConfig::official().validate("task.mask").unwrap();
        let bad = ObjectMaskConfig { position_noise: -0.1, ..ObjectMaskConfig::paper() };
        let e = bad.validate("task.mask").unwrap_err().to_string();
        assert!(e.contains("task.mask.position_noise = -0.1"), "{e}");
    }

    #[test]
    fn noise_and_offsets_stay_within_their_ranges() {
        let cfg = ObjectMaskConfig::official();
        let mut mask = StaticObjectMask::new(cfg.clone());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let s = resting_snapshot();
        let truth = Pose::new(Vec3::new(0.3, 0.0, 0.45), Quat::identity());
        for _ in 0..200 {
            mask.reset(&mut rng);
            assert!((cfg.tag_distance[0]..=cfg.tag_distance[1]).contains(&mask.tag_distance()));
            let e = mask.perceive(&s, &truth, &mut rng);
            let err = e.pose.translation.vector - Vec3::new(0.3, 0.0, -0.35);
            assert!(err.iter().all(|c| c.abs() <= cfg.position_noise + 1e-6), "{err:?}");
            assert!(
                e.pose.rotation.angle()
                    <= (cfg.rotation_offset_deg + cfg.rotation_noise_deg).to_radians() + 1e-5
            );
        }
    }
}
