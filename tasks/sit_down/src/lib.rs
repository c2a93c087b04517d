//! The `sit_down` task: the G1 starts anywhere in the room, walks to a chair (a thin static
//! platform) and sits on it (paper appendix "Sit Down and Lie Down").
//!
//! - scene: [`scene`] (chair placement), randomized per episode;
//! - observations: the 9-D chair pose through a static-object mask (both from the task kit,
//!   [`physhsi_core::task::kit`]);
//! - rewards: [`rewards`] r_loco and r_sit (paper and release forms);
//! - resets, termination and success: [`env`].

pub mod config;
pub mod env;
pub mod rewards;
pub mod scene;

use config::SitDownConfig;
use env::{INFO_NAMES, Motion, SitDownEnv};
use physhsi_core::Profile;
use physhsi_core::motion::features::AmpLayout;
use physhsi_core::motion::library::{LibraryOptions, MotionLib};
use physhsi_core::motion::skills::SkillConfig;
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::kit::object_mask::StaticObjectMask;
use physhsi_core::task::kit::object_observation::ObjectPoseObservation;
use physhsi_core::task::kit::overrides::{default_pose_starts, official_style_weight};
use physhsi_core::task::{BuildContext, SceneSet, Task, TaskBuild, WeightedReward};
use rewards::{CHAIR, loco_reward, sit_reward};
use std::sync::Arc;

/// Registered name of the task.
pub const NAME: &str = "sit_down";

/// The sit_down task.
#[derive(Debug, Clone, Copy, Default)]
pub struct SitDown;

physhsi_core::register_task!(NAME, "walk to a chair anywhere in the room and sit on it", || Box::new(
    SitDown
));

impl Task for SitDown {
    fn default_config(&self, profile: Profile) -> anyhow::Result<toml::Table> {
        Ok(toml::Table::try_from(SitDownConfig::for_profile(profile))?)
    }

    fn default_overrides(&self, profile: Profile) -> Vec<String> {
        // The release's sitdown `amp_coef`.
        official_style_weight(profile, 0.35)
    }

    fn evaluation_overrides(&self, scenes: SceneSet) -> Vec<String> {
        // The paper evaluates from the default pose at rest with the chair drawn from `scenes`.
        let mut sets = default_pose_starts("task.rsi.reference_probability");
        sets.extend([
            format!("task.scene.mode={}", scenes.as_str()),
            "task.scene.clip_phase=[0.0, 0.0]".into(),
        ]);
        sets
    }

    fn reference_start_overrides(&self) -> Option<Vec<String>> {
        // The skill mix stays the config's (`task.rsi.loco_weight`, `task.rsi.sit_weight`).
        Some(vec!["task.rsi.reference_probability=1.0".into()])
    }

    fn build(&self, ctx: &BuildContext<'_>) -> anyhow::Result<TaskBuild> {
        let cfg: SitDownConfig = toml::Value::Table(ctx.config.clone())
            .try_into()
            .map_err(|e| anyhow::anyhow!("config section `task` of sit_down is invalid: {e}"))?;
        cfg.validate()?;
        let skill_path = ctx.assets.skill_config(&cfg.skill_config);
        let skills = SkillConfig::read(&skill_path)?;
        let options = match ctx.profile {
            Profile::Paper => LibraryOptions::default(),
            Profile::Official => LibraryOptions::official("sitdown"),
        };
        let lib = Arc::new(MotionLib::from_skill_config(&skills, options)?);
        let rsi = HybridRsi::new(
            lib.clone(),
            "task.rsi.reference_probability",
            cfg.rsi.reference_probability,
            &[("loco", cfg.rsi.loco_weight), ("sitDown", cfg.rsi.sit_weight)],
        )?;
        let motion = Arc::new(Motion { sit_skill: lib.skill_index("sitDown").ok(), rsi });
        let amp_layout = match ctx.profile {
            Profile::Paper => AmpLayout::PAPER_SIT_DOWN,
            Profile::Official => AmpLayout::SIT_DOWN,
        };
        let reset_cfg = ctx.reset.clone();
        let env_cfg = cfg.clone();
        let make_env = move |_| {
            Ok(Box::new(SitDownEnv::new(env_cfg.clone(), reset_cfg.clone(), Some(motion.clone()))) as _)
        };
        Ok(TaskBuild::new(cfg.episode_length_s, make_env)
            .reward(WeightedReward::new(loco_reward(&cfg.rewards), cfg.rewards.loco_weight))
            .reward(WeightedReward::new(sit_reward(&cfg.rewards), cfg.rewards.sit_weight))
            .observation(
                ObjectPoseObservation::new(CHAIR, StaticObjectMask::factory(cfg.mask.clone())),
                ctx.profile == Profile::Paper,
            )
            .style(amp_layout, lib)
            .info(INFO_NAMES))
    }
}
