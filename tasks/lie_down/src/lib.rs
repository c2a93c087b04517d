//! The `lie_down` task: the G1 starts anywhere in the room, walks to a bed (a static box), sits
//! on its edge and lies down on it face up (paper appendix "Sit Down and Lie Down").
//!
//! - scene: [`scene`] (the bed as the release's sofa box around its reference point, placed
//!   around the robot or as a lieDown clip has it);
//! - stages: [`stage`] (walk and sit, then lie, once the robot has sat);
//! - observations: the 9-D bed pose through a static-object mask (the task kit's);
//! - rewards: [`rewards`] r_loco, r_sit and r_lie (paper and release forms);
//! - resets, termination and success: [`env`].

pub mod config;
pub mod env;
pub mod rewards;
pub mod scene;
pub mod stage;

use config::LieDownConfig;
use env::{INFO_NAMES, LieDownEnv, Motion};
use physhsi_core::Profile;
use physhsi_core::motion::features::AmpLayout;
use physhsi_core::motion::library::{LibraryOptions, MotionLib};
use physhsi_core::motion::skills::SkillConfig;
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::kit::object_mask::StaticObjectMask;
use physhsi_core::task::kit::object_observation::ObjectPoseObservation;
use physhsi_core::task::kit::overrides::{default_pose_starts, official_style_weight};
use physhsi_core::task::{BuildContext, SceneSet, Task, TaskBuild, WeightedReward};
use rewards::{BedSitReward, LieReward, loco_reward};
use scene::BED;
use stage::ClipStages;
use std::sync::Arc;

/// Registered name of the task.
pub const NAME: &str = "lie_down";

/// The name of the lying skill in the release's skill config.
const LIE_SKILL: &str = "lieDown";

/// Sampling of the lieDown clips for the stage their starts begin in: the control period
/// (50 Hz); the paper's rule latches on the first seated sample.
const CLIP_STAGE_STEP_S: f32 = 0.02;

/// The lie_down task.
#[derive(Debug, Clone, Copy, Default)]
pub struct LieDown;

physhsi_core::register_task!(
    NAME,
    "walk to a bed anywhere in the room, sit on it and lie down face up",
    || { Box::new(LieDown) }
);

impl Task for LieDown {
    fn default_config(&self, profile: Profile) -> anyhow::Result<toml::Table> {
        Ok(toml::Table::try_from(LieDownConfig::for_profile(profile))?)
    }

    fn default_overrides(&self, profile: Profile) -> Vec<String> {
        // The release's liedown `amp_coef`.
        official_style_weight(profile, 0.35)
    }

    fn evaluation_overrides(&self, scenes: SceneSet) -> Vec<String> {
        // Default-pose starts at rest, the bed drawn from `scenes`.
        let mut sets = default_pose_starts("task.rsi.reference_probability");
        sets.push(format!("task.scene.mode={}", scenes.as_str()));
        sets
    }

    fn reference_start_overrides(&self) -> Option<Vec<String>> {
        Some(vec!["task.rsi.reference_probability=1.0".into()])
    }

    fn build(&self, ctx: &BuildContext<'_>) -> anyhow::Result<TaskBuild> {
        let cfg: LieDownConfig = toml::Value::Table(ctx.config.clone())
            .try_into()
            .map_err(|e| anyhow::anyhow!("config section `task` of lie_down is invalid: {e}"))?;
        cfg.validate()?;
        let skills = SkillConfig::read(&ctx.assets.skill_config(&cfg.skill_config))?;
        let options = match ctx.profile {
            Profile::Paper => LibraryOptions::default(),
            Profile::Official => LibraryOptions::official("liedown"),
        };
        let lib = Arc::new(MotionLib::from_skill_config(&skills, options)?);
        let rsi = HybridRsi::new(
            lib.clone(),
            "task.rsi.reference_probability",
            cfg.rsi.reference_probability,
            &[("loco", cfg.rsi.loco_weight), (LIE_SKILL, cfg.rsi.lie_weight)],
        )?;
        let lie_skill = lib.skill_index(LIE_SKILL).ok();
        let clip_stages = lie_skill
            .map(|skill| ClipStages::new(&cfg.stage, &lib, ctx.model, skill, CLIP_STAGE_STEP_S))
            .unwrap_or_default();
        let motion = Arc::new(Motion { lie_skill, rsi, clip_stages });
        let amp_layout = match ctx.profile {
            Profile::Paper => AmpLayout::PAPER_LIE_DOWN,
            Profile::Official => AmpLayout::LIE_DOWN,
        };
        let (reset_cfg, env_cfg) = (ctx.reset.clone(), cfg.clone());
        let make_env = move |_| {
            Ok(Box::new(LieDownEnv::new(env_cfg.clone(), reset_cfg.clone(), Some(motion.clone()))) as _)
        };
        let r = &cfg.rewards;
        Ok(TaskBuild::new(cfg.episode_length_s, make_env)
            .reward(WeightedReward::new(loco_reward(r), r.loco_weight))
            .reward(WeightedReward::new(BedSitReward::new(r), r.sit_weight))
            .reward(WeightedReward::new(LieReward::new(r), r.lie_weight))
            .observation(
                ObjectPoseObservation::new(BED, StaticObjectMask::factory(cfg.mask.clone())),
                ctx.profile == Profile::Paper,
            )
            .style(amp_layout, lib)
            .info(INFO_NAMES))
    }
}
