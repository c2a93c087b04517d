//! The `carry_box` task: the G1 walks to a box standing on a platform anywhere in the room,
//! picks it up, carries it and puts it down on a target platform (paper appendix "Carry Box").
//!
//! - scene: [`scene`] (a dynamic box, the start platform under it, the target platform under the
//!   goal; sizes, densities and heights drawn per episode);
//! - perception: [`mask`] (the head camera's view of the tag on the box through the perception
//!   crate's visibility test, the coarse estimate before it, the mask while the box is in the
//!   hands);
//! - observation: [`observation`] (box pose, size and goal, 15 values, in every history slot);
//! - rewards: [`rewards`] (the paper's r_loco, r_carry, r_pick, r_put; the release's walk,
//!   carry-up, relocation and stand-up terms);
//! - resets, the pick-up stage, termination and success: [`env`].
//!
//! Training in two stages, as the release (spec §7.4): stage 1 with the style weight 0.25 and no
//! box-tilt termination; stage 2 resumed from stage 1's checkpoint (policy, discriminator,
//! optimizer and iteration counter) with 0.30 and the termination on — [`STAGE_2_OVERRIDES`].

pub mod config;
pub mod env;
pub mod mask;
pub mod observation;
pub mod rewards;
pub mod scene;

use config::{CarryBoxConfig, SceneConfig};
use env::{CarryBoxEnv, INFO_NAMES, Motion, PICKED_UP};
use observation::{BoxTaskObservation, ObservationFlag};
use physhsi_core::Profile;
use physhsi_core::motion::features::{AmpLayout, CARRY_BOX_RADIUS};
use physhsi_core::motion::library::{LibraryOptions, MotionLib};
use physhsi_core::motion::skills::SkillConfig;
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::kit::object_mask::StaticObjectMask;
use physhsi_core::task::kit::overrides::default_pose_starts;
use physhsi_core::task::{BuildContext, SceneSet, Task, TaskBuild};
use scene::BOX;
use std::sync::Arc;

/// Registered name of the task.
pub const NAME: &str = "carry_box";

/// The release's stage-1 style weight (`carrybox` `amp_coef`).
pub const STAGE_1_STYLE_WEIGHT: f32 = 0.25;

/// What stage 2 changes (`carrybox_resume`, spec §7.4): the style weight 0.25 → 0.30 and the
/// box-tilt termination on. Resume stage 1's newest checkpoint with these, in stage 1's output
/// folder: `physhsi run carry_box --mode train --out <stage 1> --resume --set
/// learn.reward.style.value=0.3 --set task.termination.box_tilt=true`.
pub const STAGE_2_OVERRIDES: [&str; 2] = ["learn.reward.style.value=0.3", "task.termination.box_tilt=true"];

/// The skill names of the release's carrybox config.
const PICK_UP: &str = "pickUp";
const CARRY_WITH: &str = "carryWith";
const PUT_DOWN: &str = "putDown";

/// The carry_box task.
#[derive(Debug, Clone, Copy, Default)]
pub struct CarryBox;

physhsi_core::register_task!(
    NAME,
    "walk to a box anywhere in the room, pick it up, carry it and put it down on a target platform",
    || { Box::new(CarryBox) }
);

impl Task for CarryBox {
    fn default_config(&self, profile: Profile) -> anyhow::Result<toml::Table> {
        Ok(toml::Table::try_from(CarryBoxConfig::for_profile(profile))?)
    }

    /// Stage 1's style weight under both profiles: the paper's "small w^S early, gradually
    /// increased", as the release schedules it.
    fn default_overrides(&self, _profile: Profile) -> Vec<String> {
        vec![format!("learn.reward.style.value={STAGE_1_STYLE_WEIGHT}")]
    }

    /// Default-pose starts at rest; in-distribution scenes are the release's training scenes
    /// (its box grid, offsets and goal rule), full scenes the paper's task space.
    fn evaluation_overrides(&self, scenes: SceneSet) -> Vec<String> {
        let scene = match scenes {
            SceneSet::InDistribution => SceneConfig::official(),
            SceneSet::Full => SceneConfig::paper(),
        };
        let mut sets = default_pose_starts("task.rsi.reference_probability");
        if let Ok(table) = toml::Table::try_from(scene) {
            sets.extend(table.iter().map(|(k, v)| format!("task.scene.{k}={v}")));
        }
        sets
    }

    fn reference_start_overrides(&self) -> Option<Vec<String>> {
        Some(vec!["task.rsi.reference_probability=1.0".into()])
    }

    fn stage_successes(&self) -> Vec<String> {
        vec![PICKED_UP.into()]
    }

    fn build(&self, ctx: &BuildContext<'_>) -> anyhow::Result<TaskBuild> {
        let cfg: CarryBoxConfig = toml::Value::Table(ctx.config.clone())
            .try_into()
            .map_err(|e| anyhow::anyhow!("config section `task` of carry_box is invalid: {e}"))?;
        cfg.validate()?;
        let skills = SkillConfig::read(&ctx.assets.skill_config(&cfg.skill_config))?;
        let options = match ctx.profile {
            Profile::Paper => LibraryOptions::default(),
            Profile::Official => LibraryOptions::official("carrybox"),
        };
        let lib = Arc::new(MotionLib::from_skill_config(&skills, options)?);
        let r = &cfg.rsi;
        let weights: Vec<(&str, f32)> = [
            ("loco", r.loco_weight),
            (PICK_UP, r.pick_up_weight),
            (CARRY_WITH, r.carry_with_weight),
            (PUT_DOWN, r.put_down_weight),
        ]
        .into_iter()
        .filter(|(_, w)| *w > 0.0)
        .collect();
        let rsi =
            HybridRsi::new(lib.clone(), "task.rsi.reference_probability", r.reference_probability, &weights)?;
        let motion = Arc::new(Motion {
            pick_up: lib.skill_index(PICK_UP).ok(),
            carry_with: lib.skill_index(CARRY_WITH).ok(),
            put_down: lib.skill_index(PUT_DOWN).ok(),
            rsi,
        });
        let amp_layout = match ctx.profile {
            Profile::Paper => AmpLayout::Paper { object_radius: CARRY_BOX_RADIUS, marker_switch: false },
            Profile::Official => AmpLayout::CarryBox,
        };
        let observation = BoxTaskObservation::new(
            cfg.mask.factory(BOX),
            StaticObjectMask::factory(cfg.goal_mask.clone()),
            ObservationFlag::release(),
        );
        let (reset_cfg, env_cfg) = (ctx.reset.clone(), cfg.clone());
        let make_env = move |_| {
            Ok(Box::new(CarryBoxEnv::new(env_cfg.clone(), reset_cfg.clone(), Some(motion.clone()))) as _)
        };
        let mut build = TaskBuild::new(cfg.episode_length_s, make_env);
        for term in cfg.rewards.terms() {
            build = build.reward(term);
        }
        // Both the paper and the release put the box observation in every history slot.
        Ok(build.observation(observation, true).style(amp_layout, lib).info(INFO_NAMES))
    }
}
