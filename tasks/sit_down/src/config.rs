//! The sit_down task's configuration (`[task]`), with the paper's values by default and the
//! release's under `profile = "official"`.

use crate::rewards::SitRewardConfig;
use physhsi_core::Profile;
use physhsi_core::task::SceneSet;
use serde::{Deserialize, Serialize};

/// A uniform range `[lo, hi]`.
pub type Range = [f32; 2];

/// Where the chair goes and what it looks like (paper appendix "Scene Randomization").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// `full`: the chair anywhere in the task space (training, paper's full-distribution
    /// evaluation); `in_distribution`: the chair placed relative to the robot as in a sitDown clip.
    pub mode: SceneSet,
    /// Chair offset from the pelvis along x and along y, each U(lo, hi) (paper [−5, 5]; release
    /// U(−4, 4) + 0.7 = [−3.3, 4.7]).
    pub offset: Range,
    /// Minimum horizontal pelvis–chair distance at a random reset (our choice, 0.5 m: a chair
    /// drawn under the robot is redrawn; the paper is silent).
    pub min_distance: f32,
    /// Seat height above the ground (paper [0.2, 0.5]; release [0.2, 0.45]).
    pub height: Range,
    /// Seat length and width, each U(lo, hi) (paper [0.3, 0.6]; release 0.30–0.48).
    pub size: Range,
    /// Platform thickness (the paper's "thin platform"; release 0.01 m).
    pub thickness: f32,
    /// The chair's +x faces the robot within ± this angle (rad), spec §5.3 (3π/8).
    pub yaw_spread: f32,
}

/// Hybrid reference-state initialization (paper §III-B, spec §5.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RsiConfig {
    /// Probability that a reset starts from a reference state (release 0.8).
    pub reference_probability: f32,
    /// Skill weights of reference-state resets (release: loco 0.8, sitDown 0.2).
    pub loco_weight: f32,
    /// Weight of the sitDown skill.
    pub sit_weight: f32,
}

/// The chair's perception model in training (paper "Object Localization" rows, spec §2.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaskConfig {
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

/// Success test (paper appendix "Success Rate Evaluation").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuccessConfig {
    /// The pelvis-contact point must be within this distance of the seat centre (0.1 m). The
    /// paper says "base position within 0.1 m of the target"; a seated pelvis frame sits ~0.15 m
    /// above the seat, so the seat-level pelvis-contact point is what is compared.
    pub distance: f32,
    /// Heading aligned with the chair within this angle (15°).
    pub heading_deg: f32,
}

/// All sit_down settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SitDownConfig {
    /// Episode time limit (15 s).
    pub episode_length_s: f32,
    /// Skill config of the motion data (`data/physhsi/config/<name>.yaml`).
    pub skill_config: String,
    /// Scene randomization.
    pub scene: SceneConfig,
    /// Reference-state initialization.
    pub rsi: RsiConfig,
    /// Perception model.
    pub mask: MaskConfig,
    /// Reward forms and weights.
    pub rewards: SitRewardConfig,
    /// Success test.
    pub success: SuccessConfig,
}

impl SitDownConfig {
    /// Defaults of `profile`.
    pub fn for_profile(profile: Profile) -> Self {
        let paper = Self {
            episode_length_s: 15.0,
            skill_config: "sitdown".into(),
            scene: SceneConfig {
                mode: SceneSet::Full,
                offset: [-5.0, 5.0],
                min_distance: 0.5,
                height: [0.2, 0.5],
                size: [0.3, 0.6],
                thickness: 0.02,
                yaw_spread: 3.0 * std::f32::consts::PI / 8.0,
            },
            rsi: RsiConfig { reference_probability: 0.8, loco_weight: 0.8, sit_weight: 0.2 },
            mask: MaskConfig {
                tag_distance: [0.7, 2.0],
                coarse_offset_xy: 0.05,
                coarse_offset_z: 0.05,
                position_noise: 0.05,
                rotation_offset_deg: 5.0,
                rotation_noise_deg: 5.0,
                positive_octant_axes: false,
            },
            rewards: SitRewardConfig::paper(),
            success: SuccessConfig { distance: 0.1, heading_deg: 15.0 },
        };
        match profile {
            Profile::Paper => paper,
            Profile::Official => Self {
                scene: SceneConfig {
                    offset: [-3.3, 4.7],
                    height: [0.2, 0.45],
                    size: [0.3, 0.48],
                    thickness: 0.01,
                    ..paper.scene
                },
                mask: MaskConfig {
                    coarse_offset_xy: 0.2,
                    coarse_offset_z: 0.4,
                    position_noise: 0.1,
                    positive_octant_axes: true,
                    ..paper.mask
                },
                rewards: SitRewardConfig::official(),
                ..paper
            },
        }
    }
}
