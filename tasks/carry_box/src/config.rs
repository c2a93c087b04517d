//! The carry_box task's configuration (`[task]`), with the paper's values by default and the
//! release's under `profile = "official"`.

use crate::mask::BoxMaskConfig;
use crate::rewards::CarryRewardConfig;
use physhsi_core::Profile;
use physhsi_core::config::{check_non_negative, check_positive, check_range};
use physhsi_core::task::kit::object_mask::ObjectMaskConfig;
pub use physhsi_core::task::kit::random::Range;
use physhsi_core::task::kit::termination::UprightLimits;
use serde::{Deserialize, Serialize};

/// How the box's size is drawn at each reset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum BoxSize {
    /// The paper: width (x and y, each) U(lo, hi) ([0.2, 0.5] m) and height U(lo, hi) ([0.15,
    /// 0.35] m).
    Uniform {
        /// Edge along x and along y, drawn independently.
        width: Range,
        /// Edge along z.
        height: Range,
    },
    /// The release (spec §6.1): `base` (0.3 × 0.3 × 0.25 m) scaled per axis by a value of a
    /// 0.1-step grid: x and y from `xy_scale` (0.7 … 1.4, eight values), z from `z_scale`
    /// (0.6 … 1.4, nine values).
    Grid {
        /// Edges at scale 1.
        base: [f32; 3],
        /// Smallest and largest x/y scale of the grid.
        xy_scale: Range,
        /// Smallest and largest z scale of the grid.
        z_scale: Range,
        /// Grid step (0.1).
        step: f32,
    },
}

/// Where the goal (the desired box centre) goes at a reset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum GoalRule {
    /// The paper: goal xy relative to the robot's start, each axis U(lo, hi) ([−4, 4] m),
    /// redrawn while it is closer than `min_box_distance` to the box (our choice: 0.6 m, the
    /// release's smallest box–goal distance; the paper is silent).
    AroundRobot {
        /// Offset from the pelvis along x and along y.
        offset: Range,
        /// Smallest horizontal box–goal distance.
        min_box_distance: f32,
    },
    /// The release (spec §5.2): at distance U(lo, hi) ([0.6, 4.0] m) from the box, at an angle
    /// U(lo, hi) degrees ([10, 80]) to either side of the box→robot direction.
    NearBox {
        /// Box–goal horizontal distance.
        distance: Range,
        /// Angle off the box→robot direction (degrees), either side.
        angle_deg: Range,
    },
}

/// Where the box and the goal go and what the box is (paper appendix "Carry Box", "Scene
/// Randomization"; spec §5.2, §6.1, §6.1b).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Magnitude of the box's offset from the pelvis along x and along y, each U(lo, hi) with a
    /// random sign (paper U[−4, 4] → [0, 4]; release ±U(0.7, 4.0)).
    pub box_offset: Range,
    /// Smallest horizontal pelvis–box distance at a reset; closer draws are redrawn (paper:
    /// silent, our 0.7 m, the near distance of r_loco; release: 0, its offsets keep ≥ 0.99 m).
    pub box_min_distance: f32,
    /// The box centre's height U(lo, hi), raised to half the box height when below it (paper
    /// [0, 0.6]; release [0, 0.65]).
    pub box_height: Range,
    /// Box size.
    pub box_size: BoxSize,
    /// Box density U(lo, hi) kg/m³ ([10, 100], paper and release): 0.07–11 kg.
    pub box_density: Range,
    /// Where the goal goes.
    pub goal: GoalRule,
    /// The goal centre's height U(lo, hi), raised to half the box height plus the platform
    /// thickness when below it (paper [0, 0.6]; release [0, 0.4]).
    pub goal_height: Range,
    /// Length and width of the two platforms (0.4 × 0.4 m, release).
    pub platform_size: [f32; 2],
    /// Thickness of the two platforms (0.02 m, release).
    pub platform_thickness: f32,
    /// The start platform's top lies this far below the box's bottom at a default start, so the
    /// box settles onto it (release 0.01 m, plus a further 0.01 m lift: a 2 cm drop).
    pub settle_drop: f32,
}

impl SceneConfig {
    /// The paper's task space.
    pub fn paper() -> Self {
        Self {
            box_offset: [0.0, 4.0],
            box_min_distance: 0.7,
            box_height: [0.0, 0.6],
            box_size: BoxSize::Uniform { width: [0.2, 0.5], height: [0.15, 0.35] },
            box_density: [10.0, 100.0],
            goal: GoalRule::AroundRobot { offset: [-4.0, 4.0], min_box_distance: 0.6 },
            goal_height: [0.0, 0.6],
            platform_size: [0.4, 0.4],
            platform_thickness: 0.02,
            settle_drop: 0.02,
        }
    }

    /// The release's training scenes.
    pub fn official() -> Self {
        Self {
            box_offset: [0.7, 4.0],
            box_min_distance: 0.0,
            box_height: [0.0, 0.65],
            box_size: BoxSize::Grid {
                base: [0.3, 0.3, 0.25],
                xy_scale: [0.7, 1.4],
                z_scale: [0.6, 1.4],
                step: 0.1,
            },
            goal: GoalRule::NearBox { distance: [0.6, 4.0], angle_deg: [10.0, 80.0] },
            goal_height: [0.0, 0.4],
            ..Self::paper()
        }
    }

    fn validate(&self) -> anyhow::Result<()> {
        check_range("task.scene.box_offset", self.box_offset, 0.0, 100.0)?;
        check_range("task.scene.box_height", self.box_height, 0.0, 3.0)?;
        check_range("task.scene.box_density", self.box_density, 0.1, 10_000.0)?;
        check_range("task.scene.goal_height", self.goal_height, 0.0, 3.0)?;
        match &self.box_size {
            BoxSize::Uniform { width, height } => {
                check_range("task.scene.box_size.width", *width, 0.02, 2.0)?;
                check_range("task.scene.box_size.height", *height, 0.02, 2.0)?;
            }
            BoxSize::Grid { base, xy_scale, z_scale, step } => {
                check_positive(
                    [("task.scene.box_size.base[0]", base[0]), ("task.scene.box_size.base[1]", base[1])]
                        .into_iter()
                        .chain([
                            ("task.scene.box_size.base[2]", base[2]),
                            ("task.scene.box_size.step", *step),
                        ]),
                )?;
                check_range("task.scene.box_size.xy_scale", *xy_scale, 0.01, 10.0)?;
                check_range("task.scene.box_size.z_scale", *z_scale, 0.01, 10.0)?;
            }
        }
        match &self.goal {
            GoalRule::AroundRobot { offset, min_box_distance } => {
                check_range("task.scene.goal.offset", *offset, -100.0, 100.0)?;
                check_non_negative([("task.scene.goal.min_box_distance", *min_box_distance)])?;
                let reach = (offset[1] - offset[0]) * std::f32::consts::SQRT_2;
                if reach <= *min_box_distance {
                    anyhow::bail!(
                        "task.scene.goal.min_box_distance = {min_box_distance} is beyond every point \
                         task.scene.goal.offset = {offset:?} can place"
                    );
                }
            }
            GoalRule::NearBox { distance, angle_deg } => {
                check_range("task.scene.goal.distance", *distance, 0.0, 100.0)?;
                check_range("task.scene.goal.angle_deg", *angle_deg, 0.0, 180.0)?;
            }
        }
        check_positive([
            ("task.scene.platform_size[0]", self.platform_size[0]),
            ("task.scene.platform_size[1]", self.platform_size[1]),
            ("task.scene.platform_thickness", self.platform_thickness),
        ])?;
        check_non_negative([
            ("task.scene.box_min_distance", self.box_min_distance),
            ("task.scene.settle_drop", self.settle_drop),
        ])?;
        if self.box_offset[1] * std::f32::consts::SQRT_2 <= self.box_min_distance {
            anyhow::bail!(
                "task.scene.box_min_distance = {} is beyond every point task.scene.box_offset = {:?} can place",
                self.box_min_distance,
                self.box_offset
            );
        }
        Ok(())
    }
}

/// Hybrid reference-state initialization (paper §III-B, spec §5.1; release `skill_init_prob`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RsiConfig {
    /// Probability that a reset starts from a reference state (release 0.8).
    pub reference_probability: f32,
    /// Weight of loco clip starts (release 0.8).
    pub loco_weight: f32,
    /// Weight of pickUp clip starts (release 0.2).
    pub pick_up_weight: f32,
    /// Weight of carryWith clip starts (release 0.2).
    pub carry_with_weight: f32,
    /// Weight of putDown clip starts (release 0.0).
    pub put_down_weight: f32,
}

/// The success tests (paper appendix "Success Rate Evaluation": "the box is placed at the target
/// position with a distance error of less than 0.1 m"), and the pick-up stage's (the paper's
/// real-robot table reports it apart).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuccessConfig {
    /// The box centre within this 3-D distance of the goal (0.1 m, paper and the release's test
    /// mode).
    pub distance: f32,
    /// And upright: the horizontal part of gravity in the box frame below this (the release's
    /// test mode, 0.2; the paper names only the distance).
    pub max_tilt: f32,
    /// The box counts as picked up once its centre rose this far above where it started
    /// (our choice: 0.1 m, well above the 2 cm a box settles at a start) …
    pub pick_lift: f32,
    /// … with the midpoint of the palms within this distance of its centre (our choice: 0.35 m,
    /// the half diagonal of the largest box), so a box knocked up in the air does not count.
    pub pick_hold_distance: f32,
}

/// When the episode ends early (spec §1.4, carrybox).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminationConfig {
    /// The pelvis tilt band (release: |roll| > 0.5, |pitch| > 1.1) and height limit (0.2 m).
    pub limits: UprightLimits,
    /// The head (`mid360_link`) below this height ends the episode (release 0.6 m).
    pub min_head_height: f32,
    /// The box's horizontal speed above this ends the episode (release 3.0 m/s).
    pub max_box_speed: f32,
    /// End the episode when the box tips over (release: stage 2, `carrybox_resume`, only).
    pub box_tilt: bool,
    /// The box has tipped over when the z of gravity in its frame exceeds this (release −0.05:
    /// about 87° of tilt).
    pub box_tilt_gravity_z: f32,
}

/// All carry_box settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarryBoxConfig {
    /// Episode time limit (release 20 s).
    pub episode_length_s: f32,
    /// Skill config of the motion data (`data/physhsi/config/<name>.yaml`).
    pub skill_config: String,
    /// Scene randomization.
    pub scene: SceneConfig,
    /// Reference-state initialization.
    pub rsi: RsiConfig,
    /// Perception model of the box (camera visibility, coarse estimate, grasp mask).
    pub mask: BoxMaskConfig,
    /// Perception model of the goal: per-step noise only (release U(±0.05) per axis, no coarse
    /// offset).
    pub goal_mask: ObjectMaskConfig,
    /// Reward forms and weights.
    pub rewards: CarryRewardConfig,
    /// Success tests.
    pub success: SuccessConfig,
    /// Early termination.
    pub termination: TerminationConfig,
}

impl CarryBoxConfig {
    /// Checks every range and length, naming the key and the value that is wrong.
    pub fn validate(&self) -> anyhow::Result<()> {
        self.scene.validate()?;
        self.mask.validate("task.mask")?;
        self.goal_mask.validate("task.goal_mask")?;
        self.rewards.validate("task.rewards")?;
        let r = &self.rsi;
        if !(0.0..=1.0).contains(&r.reference_probability) {
            anyhow::bail!(
                "task.rsi.reference_probability = {}: expected a probability in [0, 1]",
                r.reference_probability
            );
        }
        check_non_negative([
            ("task.rsi.loco_weight", r.loco_weight),
            ("task.rsi.pick_up_weight", r.pick_up_weight),
            ("task.rsi.carry_with_weight", r.carry_with_weight),
            ("task.rsi.put_down_weight", r.put_down_weight),
        ])?;
        let t = &self.termination;
        check_positive([
            ("task.episode_length_s", self.episode_length_s),
            ("task.success.distance", self.success.distance),
            ("task.success.max_tilt", self.success.max_tilt),
            ("task.success.pick_lift", self.success.pick_lift),
            ("task.success.pick_hold_distance", self.success.pick_hold_distance),
            ("task.termination.max_box_speed", t.max_box_speed),
        ])?;
        check_non_negative([("task.termination.min_head_height", t.min_head_height)])?;
        if !(-1.0..=1.0).contains(&t.box_tilt_gravity_z) {
            anyhow::bail!(
                "task.termination.box_tilt_gravity_z = {}: expected a value in [−1, 1]",
                t.box_tilt_gravity_z
            );
        }
        Ok(())
    }

    /// Defaults of `profile`.
    pub fn for_profile(profile: Profile) -> Self {
        let paper = Self {
            episode_length_s: 20.0,
            skill_config: "carrybox".into(),
            scene: SceneConfig::paper(),
            rsi: RsiConfig {
                reference_probability: 0.8,
                loco_weight: 0.8,
                pick_up_weight: 0.2,
                carry_with_weight: 0.2,
                put_down_weight: 0.0,
            },
            mask: BoxMaskConfig::paper(),
            goal_mask: goal_mask(),
            rewards: CarryRewardConfig::paper(),
            success: SuccessConfig { distance: 0.1, max_tilt: 0.2, pick_lift: 0.1, pick_hold_distance: 0.35 },
            termination: TerminationConfig {
                limits: UprightLimits {
                    max_roll: 0.5,
                    pitch_centre: 0.0,
                    pitch_half_range: 1.1,
                    min_pelvis_height: 0.2,
                },
                min_head_height: 0.6,
                max_box_speed: 3.0,
                box_tilt: false,
                box_tilt_gravity_z: -0.05,
            },
        };
        match profile {
            Profile::Paper => paper,
            Profile::Official => Self {
                scene: SceneConfig::official(),
                mask: BoxMaskConfig::official(),
                rewards: CarryRewardConfig::official(),
                ..paper
            },
        }
    }
}

/// The goal's perception model (spec §2.5): U(±0.05) per axis every step, no coarse offset, no
/// rotation (the goal is a point).
fn goal_mask() -> ObjectMaskConfig {
    ObjectMaskConfig {
        tag_distance: [0.0, 0.0],
        coarse_offset_xy: 0.0,
        coarse_offset_z: 0.0,
        position_noise: 0.05,
        rotation_offset_deg: 0.0,
        rotation_noise_deg: 0.0,
        positive_octant_axes: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_profiles_pass_and_bad_values_are_named() {
        for p in [Profile::Paper, Profile::Official] {
            CarryBoxConfig::for_profile(p).validate().unwrap();
        }
        let bad = |edit: fn(&mut CarryBoxConfig)| {
            let mut c = CarryBoxConfig::for_profile(Profile::Paper);
            edit(&mut c);
            c.validate().unwrap_err().to_string()
        };
        let e = bad(|c| c.scene.box_height = [0.6, 0.2]);
        assert!(e.contains("task.scene.box_height"), "{e}");
        let e = bad(|c| c.scene.box_size = BoxSize::Uniform { width: [0.5, 0.2], height: [0.15, 0.35] });
        assert!(e.contains("task.scene.box_size.width"), "{e}");
        let e = bad(|c| c.scene.box_min_distance = 9.0);
        assert!(e.contains("task.scene.box_min_distance") && e.contains('9'), "{e}");
        let e = bad(|c| c.rsi.reference_probability = 1.5);
        assert!(e.contains("task.rsi.reference_probability = 1.5"), "{e}");
        let e = bad(|c| c.termination.max_box_speed = 0.0);
        assert!(e.contains("task.termination.max_box_speed"), "{e}");
        let e = bad(|c| c.mask.facing_deg = [70.0, 50.0]);
        assert!(e.contains("task.mask.facing_deg"), "{e}");
    }

    #[test]
    fn the_release_scene_is_the_grid_box_near_its_goal() {
        let c = CarryBoxConfig::for_profile(Profile::Official);
        assert_eq!(c.scene.box_offset, [0.7, 4.0]);
        assert_eq!(c.scene.goal, GoalRule::NearBox { distance: [0.6, 4.0], angle_deg: [10.0, 80.0] });
        assert!(matches!(c.scene.box_size, BoxSize::Grid { .. }));
        assert!(!c.termination.box_tilt, "stage 1 trains without the box-tilt termination");
    }
}
