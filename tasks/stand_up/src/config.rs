//! The stand_up task's configuration (`[task]`), with the paper's values by default and the
//! release's under `profile = "official"`.

use crate::rewards::StandUpRewardConfig;
use physhsi_core::Profile;
use physhsi_core::config::{check_non_negative, check_positive, check_range};
use physhsi_core::task::kit::object_mask::ObjectMaskConfig;
use physhsi_core::task::kit::placement::AroundRobot;
pub use physhsi_core::task::kit::random::Range;
use physhsi_core::task::kit::termination::UprightLimits;
use serde::{Deserialize, Serialize};
use std::f32::consts::{FRAC_PI_2, PI};

/// Where the goal marker goes at a reset, relative to the robot's start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum TargetPlacement {
    /// The paper: x and y offsets from the initial base position each U(lo, hi) ([−5, 5]),
    /// redrawn while closer than `min_distance` (our choice, 1 m: the paper is silent, and a
    /// target under the chair would be reached by standing up).
    Square {
        /// Offset range per horizontal axis.
        offset: Range,
        /// Minimum horizontal distance from the initial base position.
        min_distance: f32,
    },
    /// The release (spec §5.4): distance U(lo, hi) ([4, 6] m) at an angle within ± `spread`
    /// (π/2) of the robot's heading.
    Ahead {
        /// Distance range.
        distance: Range,
        /// Half width of the angle range about the heading (rad).
        spread: f32,
    },
}

/// The chair and the goal (paper appendix "Stand Up", scene randomization).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Seat height of default starts (paper and release [0.2, 0.6] m); stable-pose starts use
    /// the height their pose was recorded on (0.20–0.70 m).
    pub height: Range,
    /// Seat length along the chair's +x (the way a seated robot faces), U(lo, hi) (paper [0.38,
    /// 0.63]; release 0.4·s², s ~ U(0.9, 1.1): [0.324, 0.484]).
    pub length: Range,
    /// Seat width (paper [0.38, 0.63]; release 0.8·s²: [0.648, 0.968]). The release draws one s
    /// for both sides; here they are drawn independently.
    pub width: Range,
    /// Platform thickness (the paper's "thin platform"; release 0.01 m).
    pub thickness: f32,
    /// Chair heading, U(lo, hi) rad. The release never turns it (−90° always, spec §5.4); the
    /// paper is silent. Default starts and stable-pose starts turn the whole seated scene with
    /// it, so it is the robot's start heading.
    pub yaw: Range,
    /// The goal marker.
    pub target: TargetPlacement,
    /// Height of the goal marker (release U(0.7, 0.8) m).
    pub target_height: Range,
    /// Loco reference starts: the chair is placed around the robot at an offset U(lo, hi) per
    /// axis, no closer than `loco_chair_min_distance` (our choice; the release leaves the chair
    /// where the previous episode had it).
    pub loco_chair_offset: Range,
    /// Minimum horizontal robot–chair distance of loco starts (1.5 m: the release's
    /// robot-to-chair threshold, so the start is past the chair).
    pub loco_chair_min_distance: f32,
    /// Robot placement of default starts: pelvis this high above the seat (release 0.2 m).
    pub pelvis_above_seat: f32,
}

/// Hybrid reference-state initialization (spec §5.1, §5.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RsiConfig {
    /// Probability that a reset starts from a reference state (release 0.8); the rest start
    /// seated in the default pose.
    pub reference_probability: f32,
    /// Weight of loco clip starts (release 0.3).
    pub loco_weight: f32,
    /// Weight of stable-sitting-pose starts (release 0.7: the standup skill's draws are
    /// replaced by one of the 136 stable poses).
    pub stand_weight: f32,
}

/// Success test (paper appendix "Success Rate Evaluation").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuccessConfig {
    /// The pelvis must first rise above this height (0.72 m).
    pub height: f32,
    /// Then the base must come within this horizontal distance of the target (0.3 m).
    pub distance: f32,
}

/// All stand_up settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StandUpConfig {
    /// Episode time limit (release 10 s).
    pub episode_length_s: f32,
    /// Skill config of the motion data (`data/physhsi/config/<name>.yaml`).
    pub skill_config: String,
    /// Chair and goal.
    pub scene: SceneConfig,
    /// Reference-state initialization.
    pub rsi: RsiConfig,
    /// Perception model of the chair.
    pub mask: ObjectMaskConfig,
    /// Perception model of the goal marker (the release: coarse offset beyond the tag
    /// distance, per-step noise; the orientation is not observed).
    pub target_mask: ObjectMaskConfig,
    /// Reward forms and weights.
    pub rewards: StandUpRewardConfig,
    /// Success test.
    pub success: SuccessConfig,
    /// Early termination: the release's tilt band and standup's pelvis height limit, 0.3 m.
    pub termination: UprightLimits,
}

impl StandUpConfig {
    /// Defaults of `profile`.
    pub fn for_profile(profile: Profile) -> Self {
        let paper = Self {
            episode_length_s: 10.0,
            skill_config: "standup".into(),
            scene: SceneConfig {
                height: [0.2, 0.6],
                length: [0.38, 0.63],
                width: [0.38, 0.63],
                thickness: 0.02,
                yaw: [-PI, PI],
                target: TargetPlacement::Square { offset: [-5.0, 5.0], min_distance: 1.0 },
                target_height: [0.7, 0.8],
                loco_chair_offset: [-3.0, 3.0],
                loco_chair_min_distance: 1.5,
                pelvis_above_seat: 0.2,
            },
            rsi: RsiConfig { reference_probability: 0.8, loco_weight: 0.3, stand_weight: 0.7 },
            mask: ObjectMaskConfig::paper(),
            target_mask: ObjectMaskConfig::paper(),
            rewards: StandUpRewardConfig::paper(),
            success: SuccessConfig { height: 0.72, distance: 0.3 },
            termination: UprightLimits::release(0.3),
        };
        match profile {
            Profile::Paper => paper,
            Profile::Official => Self {
                scene: SceneConfig {
                    length: [0.324, 0.484],
                    width: [0.648, 0.968],
                    thickness: 0.01,
                    yaw: [-FRAC_PI_2, -FRAC_PI_2],
                    target: TargetPlacement::Ahead { distance: [4.0, 6.0], spread: FRAC_PI_2 },
                    ..paper.scene
                },
                mask: ObjectMaskConfig::official(),
                target_mask: ObjectMaskConfig::official(),
                rewards: StandUpRewardConfig::official(),
                ..paper
            },
        }
    }

    /// Checks every range and length, naming the key and the value that is wrong.
    pub fn validate(&self) -> anyhow::Result<()> {
        let s = &self.scene;
        check_range("task.scene.height", s.height, 0.0, 2.0)?;
        check_range("task.scene.length", s.length, 1e-3, 10.0)?;
        check_range("task.scene.width", s.width, 1e-3, 10.0)?;
        check_range("task.scene.yaw", s.yaw, -2.0 * PI, 2.0 * PI)?;
        check_range("task.scene.target_height", s.target_height, 0.0, 3.0)?;
        check_range("task.scene.loco_chair_offset", s.loco_chair_offset, -100.0, 100.0)?;
        self.mask.validate("task.mask")?;
        self.target_mask.validate("task.target_mask")?;
        check_positive([
            ("task.episode_length_s", self.episode_length_s),
            ("task.scene.thickness", s.thickness),
            ("task.success.distance", self.success.distance),
            ("task.success.height", self.success.height),
        ])?;
        check_non_negative([
            ("task.scene.loco_chair_min_distance", s.loco_chair_min_distance),
            ("task.scene.pelvis_above_seat", s.pelvis_above_seat),
            ("task.rsi.loco_weight", self.rsi.loco_weight),
            ("task.rsi.stand_weight", self.rsi.stand_weight),
        ])?;
        let loco_chair = AroundRobot {
            offset: s.loco_chair_offset,
            min_distance: s.loco_chair_min_distance,
            yaw_spread: 0.0,
        };
        loco_chair.check_reachable("task.scene.loco_chair_min_distance", "task.scene.loco_chair_offset")?;
        match &s.target {
            TargetPlacement::Square { offset, min_distance } => {
                check_range("task.scene.target.offset", *offset, -100.0, 100.0)?;
                check_non_negative([("task.scene.target.min_distance", *min_distance)])?;
                let around = AroundRobot { offset: *offset, min_distance: *min_distance, yaw_spread: 0.0 };
                around.check_reachable("task.scene.target.min_distance", "task.scene.target.offset")?;
            }
            TargetPlacement::Ahead { distance, spread } => {
                check_range("task.scene.target.distance", *distance, 0.0, 100.0)?;
                check_non_negative([("task.scene.target.spread", *spread)])?;
            }
        }
        self.rewards.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_profiles_pass_and_bad_values_are_named() {
        for p in [Profile::Paper, Profile::Official] {
            StandUpConfig::for_profile(p).validate().unwrap();
        }
        let bad = |edit: fn(&mut StandUpConfig)| {
            let mut c = StandUpConfig::for_profile(Profile::Paper);
            edit(&mut c);
            c.validate().unwrap_err().to_string()
        };
        let e = bad(|c| c.scene.height = [0.6, 0.2]);
        assert!(e.contains("task.scene.height"), "{e}");
        let e = bad(|c| c.scene.target = TargetPlacement::Square { offset: [-0.5, 0.5], min_distance: 1.0 });
        assert!(e.contains("task.scene.target.min_distance") && e.contains("[-0.5, 0.5]"), "{e}");
        let e = bad(|c| c.rsi.stand_weight = -1.0);
        assert!(e.contains("task.rsi.stand_weight = -1"), "{e}");
        let e = bad(|c| c.success.distance = 0.0);
        assert!(e.contains("task.success.distance"), "{e}");
    }

    #[test]
    fn the_target_placement_reads_from_toml_by_its_tag() {
        let t: TargetPlacement =
            toml::from_str("kind = \"ahead\"\ndistance = [4.0, 6.0]\nspread = 1.0").unwrap();
        assert_eq!(t, TargetPlacement::Ahead { distance: [4.0, 6.0], spread: 1.0 });
        let e = toml::from_str::<TargetPlacement>("kind = \"behind\"").unwrap_err().to_string();
        assert!(e.contains("behind"), "{e}");
    }
}
