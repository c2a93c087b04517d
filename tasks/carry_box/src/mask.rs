//! The box's training-time perception model: what the head camera and the coarse-to-fine
//! estimator would report about the box (paper §IV-B and appendix "Observation Mask Strategy";
//! spec §2.5).
//!
//! Per episode: a tag distance `d_tag`, a coarse offset, the camera's field of view and the facing
//! threshold are drawn. Every step, with `d` the horizontal pelvis–box distance and `visible` the
//! perception crate's [`tag_visibility`] (the one test deploy-time perception uses) of the tag on
//! the box's top face from the head camera:
//! - `seen ← (seen ∨ visible) ∧ d < d_tag` (the estimator forgets a fine pose far away);
//! - **coarse** (`d ≥ d_tag`, or the tag never seen): the true position plus the coarse offset,
//!   orientation the world identity;
//! - **masked** (`seen`, not visible now, `d <` the grasp distance): no pose — the box is in the
//!   hands, out of the camera's view;
//! - otherwise the true pose (**fine** while visible, **propagated** by odometry after);
//! - then per-step noise: U(±n) per position axis, a rotation by U(±5°) about a random axis.

use physhsi_core::config::{check_non_negative, check_range};
use physhsi_core::perception::se3::pose_from;
use physhsi_core::perception::tag::TagLayout;
use physhsi_core::perception::visibility::{Visibility, VisibilityParams, tag_visibility};
use physhsi_core::task::kit::object_mask::{EpisodeEstimate, ObjectMaskConfig};
use physhsi_core::task::kit::random::{Range, uniform};
use physhsi_core::task::{
    EstimateState, Mask, MaskFactory, ObjectEstimate, Pose, Snapshot, estimate_in_base,
};
use physhsi_math::{Quat, Vec3};
use rand::RngCore;
use serde::{Deserialize, Serialize};

/// The box's perception model (`[task.mask]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxMaskConfig {
    /// The estimate's distances, offsets and noise, as for a static object (`[task.mask.estimate]`,
    /// the kit's): tag distance U(0.7, 2.0); coarse offset paper ±0.05, release ±0.2 xy and
    /// ±0.4 z; per-step noise ±0.05 m and ±5° (release: positive-octant axes); no per-episode
    /// rotation offset (the release has none for the box).
    pub estimate: ObjectMaskConfig,
    /// Full horizontal field of view, U(lo, hi) degrees per episode (paper: the D455's 86°;
    /// release U(85, 90)).
    pub hfov_deg: Range,
    /// Full vertical field of view, U(lo, hi) degrees (paper 57°; release U(55, 60)).
    pub vfov_deg: Range,
    /// Largest angle between the tag's normal and the direction to the camera, U(lo, hi)
    /// degrees per episode (paper 60° ± 10°; release the same, as cos U(cos 70°, cos 50°)).
    pub facing_deg: Range,
    /// Within this horizontal distance a box seen before and out of view now is masked (paper
    /// ε = 0.6 m; release 0.65).
    pub grasp_distance: f32,
    /// Edge of the AprilTag's black square on the box's top face (release 0.1 m).
    pub tag_size: f32,
    /// Every corner at least this deep in front of the camera (release 0.1 m).
    pub min_depth: f32,
    /// The tag centre within this distance of the camera (paper and release 2.5 m).
    pub max_distance: f32,
}

impl BoxMaskConfig {
    /// The paper's values (the tag distance is the release's: the paper gives none).
    pub fn paper() -> Self {
        Self {
            estimate: ObjectMaskConfig { rotation_offset_deg: 0.0, ..ObjectMaskConfig::paper() },
            hfov_deg: [86.0, 86.0],
            vfov_deg: [57.0, 57.0],
            facing_deg: [50.0, 70.0],
            grasp_distance: 0.6,
            tag_size: 0.1,
            min_depth: 0.1,
            max_distance: 2.5,
        }
    }

    /// The release's values (spec §2.5).
    pub fn official() -> Self {
        Self {
            estimate: ObjectMaskConfig {
                rotation_offset_deg: 0.0,
                position_noise: 0.05,
                ..ObjectMaskConfig::official()
            },
            hfov_deg: [85.0, 90.0],
            vfov_deg: [55.0, 60.0],
            grasp_distance: 0.65,
            ..Self::paper()
        }
    }

    /// Checks ranges and amplitudes; `section` is this table's config path, named in errors.
    pub fn validate(&self, section: &str) -> anyhow::Result<()> {
        self.estimate.validate(&format!("{section}.estimate"))?;
        check_range(&format!("{section}.hfov_deg"), self.hfov_deg, 1.0, 179.0)?;
        check_range(&format!("{section}.vfov_deg"), self.vfov_deg, 1.0, 179.0)?;
        check_range(&format!("{section}.facing_deg"), self.facing_deg, 0.0, 180.0)?;
        check_non_negative([
            (format!("{section}.grasp_distance").as_str(), self.grasp_distance),
            (format!("{section}.min_depth").as_str(), self.min_depth),
        ])?;
        physhsi_core::config::check_positive([
            (format!("{section}.tag_size").as_str(), self.tag_size),
            (format!("{section}.max_distance").as_str(), self.max_distance),
        ])
    }

    /// Makes a fresh mask of the box called `object` for every environment.
    pub fn factory(&self, object: &str) -> MaskFactory {
        let (cfg, object) = (self.clone(), object.to_string());
        std::sync::Arc::new(move || Box::new(BoxMask::new(cfg.clone(), &object)) as Box<dyn Mask>)
    }
}

/// The four world corners of the tag at the centre of the top face of a box at `pose` with half
/// extents `half`, the tag's normal the box's +z (spec §2.5).
pub fn top_tag_corners(pose: &Pose, half: &Vec3, tag_size: f32) -> [nalgebra::Point3<f32>; 4] {
    let face_centre = pose.pos + pose.rot * Vec3::new(0.0, 0.0, half.z);
    TagLayout { id: 0, size: tag_size }.corners_in(&pose_from(face_centre, pose.rot))
}

/// Per-env perception model of the box.
#[derive(Debug, Clone)]
pub struct BoxMask {
    cfg: BoxMaskConfig,
    object: String,
    episode: EpisodeEstimate,
    params: VisibilityParams,
    seen: bool,
}

impl BoxMask {
    /// The mask of the box called `object` with `cfg`; call [`Mask::reset`] before use.
    pub fn new(cfg: BoxMaskConfig, object: &str) -> Self {
        let params = VisibilityParams {
            hfov: cfg.hfov_deg[0].to_radians(),
            vfov: cfg.vfov_deg[0].to_radians(),
            facing_cos: cfg.facing_deg[1].to_radians().cos(),
            min_depth: cfg.min_depth,
            max_distance: cfg.max_distance,
        };
        let episode = EpisodeEstimate {
            tag_distance: cfg.estimate.tag_distance[0],
            coarse_offset: Vec3::zeros(),
            rotation_offset: Quat::identity(),
        };
        Self { cfg, object: object.into(), episode, params, seen: false }
    }

    /// This episode's visibility thresholds.
    pub fn params(&self) -> &VisibilityParams {
        &self.params
    }

    /// This episode's tag distance.
    pub fn tag_distance(&self) -> f32 {
        self.episode.tag_distance
    }

    /// Whether the tag on the box at `truth` is visible from the head camera of `s`.
    pub fn visibility(&self, s: &Snapshot, truth: &Pose) -> Visibility {
        let half = s.object(&self.object).map_or(Vec3::repeat(0.1), |o| o.half_extents);
        let camera = pose_from(s.links.camera.pos, s.links.camera.rot);
        tag_visibility(&camera, &top_tag_corners(truth, &half, self.cfg.tag_size), &self.params)
    }
}

impl Mask for BoxMask {
    fn reset(&mut self, rng: &mut dyn RngCore) {
        let c = &self.cfg;
        self.episode = c.estimate.draw_episode(rng);
        self.params.hfov = uniform(rng, c.hfov_deg).to_radians();
        self.params.vfov = uniform(rng, c.vfov_deg).to_radians();
        self.params.facing_cos = uniform(rng, c.facing_deg).to_radians().cos();
        self.seen = false;
    }

    fn perceive(&mut self, s: &Snapshot, truth: &Pose, rng: &mut dyn RngCore) -> ObjectEstimate {
        let d = (truth.pos - s.base.pos).xy().norm();
        let visible = self.visibility(s, truth).visible();
        self.seen = (self.seen || visible) && d < self.episode.tag_distance;
        let estimate = &self.cfg.estimate;
        let (mut pose, state) = if !self.seen {
            (estimate.coarse_pose(&self.episode, truth), EstimateState::Coarse)
        } else if !visible && d < self.cfg.grasp_distance {
            return estimate_in_base(s, truth, EstimateState::Masked, 0.0);
        } else if visible {
            (*truth, EstimateState::Fine)
        } else {
            (*truth, EstimateState::Propagated)
        };
        estimate.add_noise(&self.episode, &mut pose, rng);
        estimate_in_base(s, &pose, state, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use physhsi_core::task::ObjectSnapshot;
    use physhsi_core::task::test_support::resting_snapshot;
    use rand::SeedableRng;

    /// A robot at the origin facing +x whose head camera looks down 49° ahead from 1.2 m (the
    /// optical frame: z forward, x right, y down).
    fn scene(box_pos: Vec3) -> Snapshot {
        let mut s = resting_snapshot();
        s.base.pos = Vec3::new(0.0, 0.0, 0.75);
        let down = 49f32.to_radians();
        let look = Quat::from_axis_angle(&nalgebra::Vector3::y_axis(), down);
        let optical = Quat::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
            nalgebra::Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0),
        ));
        s.links.camera = Pose::new(Vec3::new(0.1, 0.0, 1.2), look * optical);
        s.objects.push(ObjectSnapshot {
            name: "box".into(),
            pose: Pose::new(box_pos, Quat::identity()),
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            half_extents: Vec3::new(0.15, 0.15, 0.125),
            enabled: true,
        });
        s
    }

    fn quiet() -> BoxMaskConfig {
        let paper = BoxMaskConfig::paper();
        let estimate = ObjectMaskConfig {
            position_noise: 0.0,
            rotation_noise_deg: 0.0,
            tag_distance: [1.5, 1.5],
            ..paper.estimate
        };
        BoxMaskConfig { estimate, ..paper }
    }

    fn perceive(mask: &mut BoxMask, s: &Snapshot, rng: &mut rand_chacha::ChaCha8Rng) -> ObjectEstimate {
        let truth = s.object("box").unwrap().pose;
        mask.perceive(s, &truth, rng)
    }

    /// The mask's visibility is the perception crate's test on the same camera and corners.
    #[test]
    fn the_mask_sees_what_the_perception_visibility_test_sees() {
        let cfg = quiet();
        let mut mask = BoxMask::new(cfg.clone(), "box");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        mask.reset(&mut rng);
        for (x, y, z) in [(1.0, 0.0, 0.3), (1.2, 0.6, 0.1), (0.3, 0.0, 0.7), (2.8, 0.0, 0.3), (1.0, 1.5, 0.3)]
        {
            let s = scene(Vec3::new(x, y, z));
            let truth = s.object("box").unwrap().pose;
            let corners = top_tag_corners(&truth, &Vec3::new(0.15, 0.15, 0.125), cfg.tag_size);
            let camera = pose_from(s.links.camera.pos, s.links.camera.rot);
            assert_eq!(mask.visibility(&s, &truth), tag_visibility(&camera, &corners, mask.params()));
        }
        // In front and below the camera: seen; beside the robot: out of the field of view.
        assert!(
            mask.visibility(
                &scene(Vec3::new(1.0, 0.0, 0.3)),
                &Pose::new(Vec3::new(1.0, 0.0, 0.3), Quat::identity())
            )
            .visible()
        );
        let side = Vec3::new(0.2, 1.0, 0.3);
        assert!(!mask.visibility(&scene(side), &Pose::new(side, Quat::identity())).in_fov);
    }

    /// The truth table: coarse until seen within the tag distance, fine while visible,
    /// propagated out of view beyond the grasp distance, masked out of view within it, and
    /// coarse again once the robot is beyond the tag distance.
    #[test]
    fn coarse_then_fine_then_masked_in_the_hands_then_coarse_far_away() {
        let mut mask = BoxMask::new(quiet(), "box");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        mask.reset(&mut rng);
        let state = |mask: &mut BoxMask, p: Vec3, rng: &mut _| perceive(mask, &scene(p), rng).state;
        // Out of view and never seen, even near: coarse.
        assert_eq!(state(&mut mask, Vec3::new(0.2, 0.5, 0.3), &mut rng), EstimateState::Coarse);
        // Visible but beyond the tag distance (1.5 m): coarse.
        assert_eq!(state(&mut mask, Vec3::new(1.8, 0.0, 0.3), &mut rng), EstimateState::Coarse);
        // Visible within it: fine, with the true pose.
        let s = scene(Vec3::new(1.0, 0.0, 0.3));
        let e = perceive(&mut mask, &s, &mut rng);
        assert_eq!(e.state, EstimateState::Fine);
        assert!((e.pose.translation.vector - Vec3::new(1.0, 0.0, -0.45)).norm() < 1e-5);
        // Out of view beyond the grasp distance (0.6 m): propagated.
        assert_eq!(state(&mut mask, Vec3::new(0.7, 1.0, 0.3), &mut rng), EstimateState::Propagated);
        // Out of view within it (held above the camera): masked, read as the mask values.
        let held = perceive(&mut mask, &scene(Vec3::new(0.25, 0.0, 1.1)), &mut rng);
        assert_eq!(held.state, EstimateState::Masked);
        // Beyond the tag distance the estimator forgets: coarse, and coarse again when back near
        // and out of view.
        assert_eq!(state(&mut mask, Vec3::new(3.0, 0.0, 0.3), &mut rng), EstimateState::Coarse);
        assert_eq!(state(&mut mask, Vec3::new(0.25, 0.0, 1.1), &mut rng), EstimateState::Coarse);
    }

    #[test]
    fn episode_draws_stay_in_their_ranges_and_a_coarse_estimate_has_the_world_identity() {
        let cfg = BoxMaskConfig::official();
        let mut mask = BoxMask::new(cfg.clone(), "box");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..100 {
            mask.reset(&mut rng);
            let p = mask.params();
            assert!((85f32.to_radians() - 1e-5..=90f32.to_radians() + 1e-5).contains(&p.hfov));
            assert!((55f32.to_radians() - 1e-5..=60f32.to_radians() + 1e-5).contains(&p.vfov));
            assert!(
                (70f32.to_radians().cos() - 1e-5..=50f32.to_radians().cos() + 1e-5).contains(&p.facing_cos)
            );
            assert!((0.7..=2.0).contains(&mask.tag_distance()));
            let s = scene(Vec3::new(3.0, 0.0, 0.3));
            let e = perceive(&mut mask, &s, &mut rng);
            assert_eq!(e.state, EstimateState::Coarse);
            // The world identity seen from a pelvis facing +x is the identity, up to the noise.
            assert!(e.pose.rotation.angle() <= 5f32.to_radians() + 1e-5);
            let err = e.pose.translation.vector - Vec3::new(3.0, 0.0, -0.45);
            assert!(
                err.xy().iter().all(|c| c.abs() <= 0.2 + 0.05 + 1e-5) && err.z.abs() <= 0.45 + 1e-5,
                "{err:?}"
            );
        }
    }
}
