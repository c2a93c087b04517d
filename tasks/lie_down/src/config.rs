//! The lie_down task's configuration (`[task]`), with the paper's values by default and the
//! release's under `profile = "official"`.

use crate::rewards::LieRewardConfig;
use crate::stage::StageRule;
use physhsi_core::Profile;
use physhsi_core::config::{check_non_negative, check_positive, check_range};
use physhsi_core::task::SceneSet;
use physhsi_core::task::kit::object_mask::ObjectMaskConfig;
use physhsi_core::task::kit::placement::AroundRobot;
pub use physhsi_core::task::kit::random::Range;
use physhsi_core::task::kit::termination::UprightLimits;
use serde::{Deserialize, Serialize};

/// How the bed's size is drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum BedSize {
    /// The paper: length U(lo, hi) ([1.2, 3.2] m) and width U(lo, hi) ([0.38, 0.63] m), drawn
    /// independently.
    Independent {
        /// Length along the bed's +x (the way a lying robot's body points).
        length: Range,
        /// Width along the bed's y.
        width: Range,
    },
    /// The release: the sofa box (`base` = 1.6 × 0.8 m) scaled uniformly by U(lo, hi) ([0.75,
    /// 1.25]): length 1.2–2.0 m, width 0.6–1.0 m.
    Scaled {
        /// Length and width at scale 1.
        base: [f32; 2],
        /// Scale range.
        scale: Range,
    },
}

/// Where the bed goes and what it looks like (paper appendix "Scene Randomization", spec §5.3,
/// §6.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// `full`: the bed anywhere in the task space (training, the paper's full-distribution
    /// evaluation); `in_distribution`: placed relative to the robot as a lieDown clip has it at
    /// its first frame.
    pub mode: SceneSet,
    /// Offset of the bed's reference point from the pelvis along x and along y, each U(lo, hi)
    /// (paper [−5, 5]; release U(−4, 4) + 0.7 = [−3.3, 4.7]).
    pub offset: Range,
    /// Minimum horizontal distance between the pelvis and the bed's footprint at a random reset
    /// (our choice, 0.5 m: the paper is silent, and a bed drawn over the robot would start it
    /// inside the box). Draws closer than this are redrawn.
    pub clearance: f32,
    /// Height of the lying surface above the ground (paper [0.2, 0.5]; release [0.15, 0.45]).
    /// The bed is a box from the ground up to it.
    pub height: Range,
    /// Bed size.
    pub size: BedSize,
    /// The bed's sitting side (+y) faces the robot within ± this angle (rad): the release's
    /// yaw = direction bed→robot + U(π + 0.8, 2π − 0.8), i.e. ± (π/2 − 0.8) ≈ 44° (spec §5.3).
    pub yaw_spread: f32,
}

impl SceneConfig {
    /// The placement rule of the bed's reference point in `full` scenes (its heading is turned
    /// by −π/2 afterwards: the rule aims the bed's +x, the bed's sitting side is +y).
    pub fn around_robot(&self) -> AroundRobot {
        AroundRobot { offset: self.offset, min_distance: self.clearance, yaw_spread: self.yaw_spread }
    }
}

/// Hybrid reference-state initialization (paper §III-B, spec §5.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RsiConfig {
    /// Probability that a reset starts from a reference state (release 0.8).
    pub reference_probability: f32,
    /// Weight of loco clip starts (release 0.8).
    pub loco_weight: f32,
    /// Weight of lieDown clip starts (release 0.2).
    pub lie_weight: f32,
}

/// Success test (paper appendix "Success Rate Evaluation": "the robot's base position is within
/// 0.1 m of the target location, with its heading aligned to the bed orientation; the body
/// direction from head to feet must also be parallel to the bed, both with a tolerance of 15°").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuccessConfig {
    /// The pelvis must be within this horizontal distance of the lying spot (0.1 m).
    pub distance: f32,
    /// Where a lying pelvis rests, along the bed's +x from its reference point (m): −0.2, where
    /// every lieDown clip of the release ends (the release puts the reference point 0.2 m from
    /// the last frame's pelvis, spec §8.3).
    pub lie_offset: f32,
    /// The horizontal head-to-feet direction must be within this angle of the bed's +x (15°).
    pub direction_deg: f32,
    /// Lying face up: the pelvis's forward axis within this angle of vertical. Our reading of
    /// the paper's "heading aligned to the bed" for a lying robot, whose horizontal heading is
    /// undefined: 30°; the six lieDown clips end at 8–21°.
    pub face_up_deg: f32,
}

/// When the episode ends early (spec §1.4, liedown).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminationConfig {
    /// The release's tilt band and liedown's pelvis height limit (0.25 m).
    pub limits: UprightLimits,
    /// The tilt test applies only while the pelvis is farther than this from the bed's
    /// reference point (3-D, release 1.5 m): lying down is a large tilt.
    pub tilt_beyond: f32,
}

/// All lie_down settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LieDownConfig {
    /// Episode time limit (release 15 s).
    pub episode_length_s: f32,
    /// Skill config of the motion data (`data/physhsi/config/<name>.yaml`).
    pub skill_config: String,
    /// Scene randomization.
    pub scene: SceneConfig,
    /// Reference-state initialization.
    pub rsi: RsiConfig,
    /// Perception model of the bed.
    pub mask: ObjectMaskConfig,
    /// When the robot counts as sat on the bed (the lying stage begins).
    pub stage: StageRule,
    /// Reward forms and weights.
    pub rewards: LieRewardConfig,
    /// Success test.
    pub success: SuccessConfig,
    /// Early termination.
    pub termination: TerminationConfig,
}

impl LieDownConfig {
    /// Checks every range and length, naming the key and the value that is wrong.
    pub fn validate(&self) -> anyhow::Result<()> {
        let s = &self.scene;
        check_range("task.scene.offset", s.offset, -100.0, 100.0)?;
        check_range("task.scene.height", s.height, 0.05, 2.0)?;
        match &s.size {
            BedSize::Independent { length, width } => {
                check_range("task.scene.size.length", *length, 0.1, 10.0)?;
                check_range("task.scene.size.width", *width, 0.1, 10.0)?;
            }
            BedSize::Scaled { base, scale } => {
                check_positive([("task.scene.size.base[0]", base[0]), ("task.scene.size.base[1]", base[1])])?;
                check_range("task.scene.size.scale", *scale, 0.01, 10.0)?;
            }
        }
        self.mask.validate("task.mask")?;
        self.stage.validate("task.stage")?;
        check_positive([
            ("task.episode_length_s", self.episode_length_s),
            ("task.success.distance", self.success.distance),
            ("task.success.direction_deg", self.success.direction_deg),
            ("task.success.face_up_deg", self.success.face_up_deg),
            ("task.rewards.near_distance", self.rewards.near_distance),
        ])?;
        check_non_negative([
            ("task.scene.clearance", s.clearance),
            ("task.termination.tilt_beyond", self.termination.tilt_beyond),
        ])?;
        s.around_robot().check_reachable("task.scene.clearance", "task.scene.offset")?;
        Ok(())
    }

    /// Defaults of `profile`.
    pub fn for_profile(profile: Profile) -> Self {
        let paper = Self {
            episode_length_s: 15.0,
            skill_config: "liedown".into(),
            scene: SceneConfig {
                mode: SceneSet::Full,
                offset: [-5.0, 5.0],
                clearance: 0.5,
                height: [0.2, 0.5],
                size: BedSize::Independent { length: [1.2, 3.2], width: [0.38, 0.63] },
                yaw_spread: std::f32::consts::FRAC_PI_2 - 0.8,
            },
            rsi: RsiConfig { reference_probability: 0.8, loco_weight: 0.8, lie_weight: 0.2 },
            mask: ObjectMaskConfig::paper(),
            stage: StageRule::paper(),
            rewards: LieRewardConfig::paper(),
            success: SuccessConfig {
                distance: 0.1,
                lie_offset: -0.2,
                direction_deg: 15.0,
                face_up_deg: 30.0,
            },
            termination: TerminationConfig { limits: UprightLimits::release(0.25), tilt_beyond: 1.5 },
        };
        match profile {
            Profile::Paper => paper,
            Profile::Official => Self {
                scene: SceneConfig {
                    offset: [-3.3, 4.7],
                    height: [0.15, 0.45],
                    size: BedSize::Scaled { base: [1.6, 0.8], scale: [0.75, 1.25] },
                    ..paper.scene
                },
                mask: ObjectMaskConfig::official(),
                stage: StageRule::official(),
                rewards: LieRewardConfig::official(),
                ..paper
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_profiles_pass_and_bad_values_are_named() {
        for p in [Profile::Paper, Profile::Official] {
            LieDownConfig::for_profile(p).validate().unwrap();
        }
        let bad = |edit: fn(&mut LieDownConfig)| {
            let mut c = LieDownConfig::for_profile(Profile::Paper);
            edit(&mut c);
            c.validate().unwrap_err().to_string()
        };
        let e = bad(|c| c.scene.height = [0.5, 0.2]);
        assert!(e.contains("task.scene.height"), "{e}");
        let e = bad(|c| c.scene.size = BedSize::Independent { length: [3.0, 1.0], width: [0.4, 0.6] });
        assert!(e.contains("task.scene.size.length"), "{e}");
        let e = bad(|c| c.scene.clearance = 9.0);
        assert!(e.contains("task.scene.clearance") && e.contains('9'), "{e}");
        let e = bad(|c| c.success.direction_deg = 0.0);
        assert!(e.contains("task.success.direction_deg"), "{e}");
        let e = bad(|c| c.stage = StageRule::Counter { distance: 0.3, height: 0.1, steps: 0 });
        assert!(e.contains("task.stage.steps"), "{e}");
    }

    #[test]
    fn the_release_bed_is_the_scaled_sofa() {
        let c = LieDownConfig::for_profile(Profile::Official);
        assert_eq!(c.scene.size, BedSize::Scaled { base: [1.6, 0.8], scale: [0.75, 1.25] });
        assert_eq!(c.scene.height, [0.15, 0.45]);
        // π + 0.8 … 2π − 0.8 about the bed→robot direction is ±(π/2 − 0.8) about its +y.
        assert!((c.scene.yaw_spread - 0.770_796).abs() < 1e-5);
    }
}
