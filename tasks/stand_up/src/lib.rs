//! The `stand_up` task: the G1 starts seated on a chair (a thin static platform), stands up and
//! walks to a goal marker (paper appendix "Stand Up").
//!
//! - scene and starts: [`scene`] (seated default pose, the release's 136 stable sitting poses,
//!   loco clip states; the goal marker);
//! - observations: the 9-D chair pose and the 3-D goal position (12-D, paper "Task
//!   Observations"), each through a static-object mask from the task kit;
//! - rewards: [`rewards`] r^standup, r^loco_tar and the release's loco_near;
//! - termination and the two-stage success test: [`env`].
//!
//! The PD law's zero action is the seated default pose (paper table "Default Pose for the Stand
//! Up Task"), as in the release.

pub mod config;
pub mod env;
pub mod rewards;
pub mod scene;

use config::StandUpConfig;
use env::{INFO_NAMES, Motion, StandUpEnv};
use physhsi_core::Profile;
use physhsi_core::motion::features::AmpLayout;
use physhsi_core::motion::library::{LibraryOptions, MotionLib};
use physhsi_core::motion::rsi::StablePose;
use physhsi_core::motion::skills::SkillConfig;
use physhsi_core::sim::DefaultPose;
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::kit::object_mask::StaticObjectMask;
use physhsi_core::task::kit::object_observation::{ObjectPoseObservation, ObjectPositionObservation};
use physhsi_core::task::kit::overrides::{default_pose_starts, official_style_weight};
use physhsi_core::task::{BuildContext, ObservationList, SceneSet, Task, TaskBuild, WeightedReward};
use rewards::{CHAIR, NearTargetReward, StandUpReward, TARGET, TargetReward};
use std::sync::Arc;

/// Registered name of the task.
pub const NAME: &str = "stand_up";

/// The name of the stand-up skill in the release's skill config.
const STAND_SKILL: &str = "standup";

/// The stand_up task.
#[derive(Debug, Clone, Copy, Default)]
pub struct StandUp;

physhsi_core::register_task!(NAME, "stand up from a chair and walk to a goal marker", || Box::new(StandUp));

impl Task for StandUp {
    fn default_config(&self, profile: Profile) -> anyhow::Result<toml::Table> {
        Ok(toml::Table::try_from(StandUpConfig::for_profile(profile))?)
    }

    fn default_overrides(&self, profile: Profile) -> Vec<String> {
        // The release's standup `amp_coef`.
        official_style_weight(profile, 0.35)
    }

    fn evaluation_overrides(&self, scenes: SceneSet) -> Vec<String> {
        // The paper evaluates from the seated default start, at rest. Stand-up's scenes do not
        // come from the clips (the robot starts on the chair); what varies is the goal:
        // in-distribution = where the release trains it (4–6 m ahead within ±90°), full = the
        // paper's task space (anywhere in [−5, 5]² m around the start).
        let target = match scenes {
            SceneSet::InDistribution => {
                "{kind = \"ahead\", distance = [4.0, 6.0], spread = 1.5707964}".to_string()
            }
            SceneSet::Full => "{kind = \"square\", offset = [-5.0, 5.0], min_distance = 1.0}".to_string(),
        };
        let mut sets = default_pose_starts("task.rsi.reference_probability");
        sets.push(format!("task.scene.target={target}"));
        sets
    }

    fn reference_start_overrides(&self) -> Option<Vec<String>> {
        Some(vec!["task.rsi.reference_probability=1.0".into()])
    }

    fn build(&self, ctx: &BuildContext<'_>) -> anyhow::Result<TaskBuild> {
        let cfg: StandUpConfig = toml::Value::Table(ctx.config.clone())
            .try_into()
            .map_err(|e| anyhow::anyhow!("config section `task` of stand_up is invalid: {e}"))?;
        cfg.validate()?;
        let skills = SkillConfig::read(&ctx.assets.skill_config(&cfg.skill_config))?;
        let options = match ctx.profile {
            Profile::Paper => LibraryOptions::default(),
            Profile::Official => LibraryOptions::official(STAND_SKILL),
        };
        let lib = Arc::new(MotionLib::from_skill_config(&skills, options)?);
        let rsi = HybridRsi::new(
            lib.clone(),
            "task.rsi.reference_probability",
            cfg.rsi.reference_probability,
            &[("loco", cfg.rsi.loco_weight), (STAND_SKILL, cfg.rsi.stand_weight)],
        )?;
        let stable_dir = ctx.assets.stable_sit_dir();
        let stable_poses = if cfg.rsi.stand_weight > 0.0 {
            StablePose::read_dir(&stable_dir).map_err(|e| {
                anyhow::anyhow!("stand_up: task.rsi.stand_weight > 0 needs the stable sitting poses: {e}")
            })?
        } else {
            Vec::new()
        };
        if cfg.rsi.stand_weight > 0.0 && stable_poses.is_empty() {
            anyhow::bail!(
                "stand_up: task.rsi.stand_weight = {} but {} holds no stable sitting pose (*.pt)",
                cfg.rsi.stand_weight,
                stable_dir.display()
            );
        }
        let motion = Arc::new(Motion { stand_skill: lib.skill_index(STAND_SKILL).ok(), rsi, stable_poses });
        let amp_layout = match ctx.profile {
            Profile::Paper => AmpLayout::PAPER_STAND_UP,
            Profile::Official => AmpLayout::STAND_UP,
        };
        let observation = ObservationList::new(vec![
            Box::new(ObjectPoseObservation::new(CHAIR, StaticObjectMask::factory(cfg.mask.clone()))),
            Box::new(ObjectPositionObservation::new(
                TARGET,
                StaticObjectMask::factory(cfg.target_mask.clone()),
            )),
        ]);
        let (reset_cfg, env_cfg) = (ctx.reset.clone(), cfg.clone());
        let make_env = move |_| {
            Ok(Box::new(StandUpEnv::new(env_cfg.clone(), reset_cfg.clone(), Some(motion.clone()))) as _)
        };
        let r = &cfg.rewards;
        Ok(TaskBuild::new(cfg.episode_length_s, make_env)
            .default_pose(DefaultPose::Seated)
            .reward(WeightedReward::new(StandUpReward::new(r.standup_height), r.standup_weight))
            .reward(WeightedReward::new(TargetReward::new(r), r.loco_weight))
            .reward(WeightedReward::new(NearTargetReward::new(r.near_distance), r.near_weight))
            .observation(observation, ctx.profile == Profile::Paper)
            .style(amp_layout, lib)
            .info(INFO_NAMES))
    }
}
