//! The sit_down task's configuration (`[task]`), with the paper's values by default and the
//! release's under `profile = "official"`.

use crate::rewards::SitRewardConfig;
use physhsi_core::Profile;
use physhsi_core::config::{check_non_negative, check_positive, check_range};
use physhsi_core::task::SceneSet;
use physhsi_core::task::kit::object_mask::ObjectMaskConfig;
use physhsi_core::task::kit::placement::AroundRobot;
pub use physhsi_core::task::kit::random::Range;
use physhsi_core::task::kit::termination::UprightLimits;
use serde::{Deserialize, Serialize};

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
    /// Reverse curriculum for default-pose starts in `in_distribution` mode (our lever, not the
    /// paper's): the chair is placed relative to the robot as the clip places it relative to its
    /// pelvis at a phase drawn U(lo, hi) (fraction of the clip's duration), moved back to the
    /// latest earlier instant at which it is at least `min_distance` away. `[0, 0]` (the
    /// default) is the clip's first frame: the paper's in-distribution scene, which evaluation
    /// always uses.
    #[serde(default = "clip_start")]
    pub clip_phase: Range,
}

fn clip_start() -> Range {
    [0.0, 0.0]
}

impl SceneConfig {
    /// The placement rule of `full` scenes.
    pub fn around_robot(&self) -> AroundRobot {
        AroundRobot { offset: self.offset, min_distance: self.min_distance, yaw_spread: self.yaw_spread }
    }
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
    /// Perception model of the chair.
    pub mask: ObjectMaskConfig,
    /// Reward forms and weights.
    pub rewards: SitRewardConfig,
    /// Success test.
    pub success: SuccessConfig,
    /// Early termination: the release's tilt band and sitdown's pelvis height limit, 0.28 m.
    #[serde(default = "termination")]
    pub termination: UprightLimits,
}

fn termination() -> UprightLimits {
    UprightLimits::release(0.28)
}

impl SitDownConfig {
    /// Checks every range and length, naming the key and the value that is wrong.
    pub fn validate(&self) -> anyhow::Result<()> {
        let s = &self.scene;
        check_range("task.scene.offset", s.offset, -100.0, 100.0)?;
        check_range("task.scene.height", s.height, 0.0, 2.0)?;
        check_range("task.scene.size", s.size, 1e-3, 10.0)?;
        check_range("task.scene.clip_phase", s.clip_phase, 0.0, 1.0)?;
        self.mask.validate("task.mask")?;
        check_positive([
            ("task.episode_length_s", self.episode_length_s),
            ("task.scene.thickness", s.thickness),
            ("task.success.distance", self.success.distance),
        ])?;
        check_non_negative([("task.scene.min_distance", s.min_distance)])?;
        // A chair is redrawn until it is min_distance away (full scenes and loco reference
        // starts): the offset square must reach that far, or the draw would never end.
        s.around_robot().check_reachable("task.scene.min_distance", "task.scene.offset")?;
        Ok(())
    }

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
                clip_phase: clip_start(),
            },
            rsi: RsiConfig { reference_probability: 0.8, loco_weight: 0.8, sit_weight: 0.2 },
            mask: ObjectMaskConfig::paper(),
            rewards: SitRewardConfig::paper(),
            success: SuccessConfig { distance: 0.1, heading_deg: 15.0 },
            termination: termination(),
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
                mask: ObjectMaskConfig::official(),
                rewards: SitRewardConfig::official(),
                ..paper
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_profiles_pass_and_bad_ranges_are_named() {
        for p in [Profile::Paper, Profile::Official] {
            SitDownConfig::for_profile(p).validate().unwrap();
        }
        let bad = |edit: fn(&mut SitDownConfig)| {
            let mut c = SitDownConfig::for_profile(Profile::Paper);
            edit(&mut c);
            c.validate().unwrap_err().to_string()
        };
        let e = bad(|c| c.scene.clip_phase = [0.8, 0.2]);
        assert!(e.contains("task.scene.clip_phase") && e.contains("[0.8, 0.2]"), "{e}");
        let e = bad(|c| c.scene.clip_phase = [0.0, 1.5]);
        assert!(e.contains("task.scene.clip_phase"), "{e}");
        let e = bad(|c| c.scene.height = [0.5, 0.2]);
        assert!(e.contains("task.scene.height"), "{e}");
        let e = bad(|c| c.episode_length_s = 0.0);
        assert!(e.contains("task.episode_length_s"), "{e}");
        let e = bad(|c| c.scene.min_distance = 8.0);
        assert!(e.contains("task.scene.min_distance") && e.contains("8"), "{e}");
    }
}
