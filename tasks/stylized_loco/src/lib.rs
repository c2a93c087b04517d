//! The `stylized_loco` task: the G1 follows a velocity command (v_x, v_y, ω_z) while walking
//! with the gait of a 100STYLE style (paper appendix "Stylized Locomotion"): the dinosaur and
//! high-knee styles of the released dataset are built in, and a style of your own is a folder of
//! clips with a `style.toml` ([`style`]), no code.
//!
//! - styles: [`style`] (built-in and folder styles, clip paths);
//! - commands: [`command`] (the release's ranges per style, zeroing, 8 s resampling);
//! - rewards: [`rewards`] (r^{G_styleLoco}: planar velocity and yaw-rate tracking);
//! - observation: [`observation`] (the command in every history slot, no scene object);
//! - ground: [`terrain`] (the release's rough terrain, a fresh map per episode, or the plane);
//! - resets and termination: [`env`] (50 / 50 default and style-clip starts);
//! - evaluation: the tracking errors per commanded-speed and yaw-rate bin ([`Task::info_bins`]).

pub mod command;
pub mod config;
pub mod env;
pub mod observation;
pub mod rewards;
pub mod style;
pub mod terrain;

use command::CommandSampler;
use config::StylizedLocoConfig;
use env::{INFO_NAMES, StyleLocoEnv};
use observation::CommandObservation;
use physhsi_core::Profile;
use physhsi_core::motion::features::AmpLayout;
use physhsi_core::motion::library::{LibraryOptions, MotionLib};
use physhsi_core::task::kit::hybrid_rsi::HybridRsi;
use physhsi_core::task::kit::overrides::{default_pose_starts, official_style_weight};
use physhsi_core::task::{BuildContext, InfoBins, SceneSet, Task, TaskBuild, TaskStyle, WeightedReward};
use rewards::{AngVelTracking, LinVelTracking};
use std::sync::Arc;
use style::{LocatedStyle, STYLE_SKILL};

/// Registered name of the task.
pub const NAME: &str = "stylized_loco";

/// The stylized_loco task.
#[derive(Debug, Clone, Copy, Default)]
pub struct StylizedLoco;

physhsi_core::register_task!(
    NAME,
    "follow a velocity command with a 100STYLE gait (--style; --set task.style_dir=<folder> for your own)",
    || Box::new(StylizedLoco)
);

impl Task for StylizedLoco {
    fn default_config(&self, profile: Profile) -> anyhow::Result<toml::Table> {
        Ok(toml::Table::try_from(StylizedLocoConfig::for_profile(profile))?)
    }

    fn default_overrides(&self, profile: Profile) -> Vec<String> {
        // The release's styleloco run: amp_coef 0.30 (dinosaur), its regularization weights
        // (dof_vel −1e-4, torque_limits −0.1) and its wider gain randomization and action
        // delay (spec §4.1, §6.4).
        let mut sets = official_style_weight(profile, 0.30);
        if profile == Profile::Official {
            sets.extend(
                [
                    "rewards.regularization.dof_vel=-1e-4",
                    "rewards.regularization.torque_limits=-0.1",
                    "randomization.kp_factor.lo=0.85",
                    "randomization.kp_factor.hi=1.15",
                    "randomization.kd_factor.lo=0.85",
                    "randomization.kd_factor.hi=1.15",
                    "randomization.max_action_delay=5",
                ]
                .map(String::from),
            );
        }
        sets
    }

    fn evaluation_overrides(&self, _scenes: SceneSet) -> Vec<String> {
        // Commands are drawn as in training; the episodes start from the default pose at rest.
        default_pose_starts("task.reference_probability")
    }

    fn reference_start_overrides(&self) -> Option<Vec<String>> {
        Some(vec!["task.reference_probability=1.0".into()])
    }

    fn styles(&self) -> Vec<TaskStyle> {
        style::BUILT_IN
            .iter()
            .filter_map(|(name, text)| {
                let style = style::Style::parse(text, name).ok()?;
                Some(TaskStyle {
                    name: name.to_string(),
                    description: style.description,
                    overrides: vec![format!("task.style={name}"), "task.style_dir=".into()],
                })
            })
            .collect()
    }

    /// The tracking errors per commanded-speed bin and per commanded-yaw-rate bin (the zeroed
    /// commands, |v| ≤ 0.2 m/s and |ω| ≤ 0.2 rad/s, fill the first speed bin and the middle
    /// yaw-rate bin).
    fn info_bins(&self) -> Vec<InfoBins> {
        let errors = vec!["lin_vel_error".to_string(), "ang_vel_error".to_string()];
        vec![
            InfoBins {
                by: "command_speed".into(),
                edges: vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.2],
                values: errors.clone(),
            },
            InfoBins {
                by: "command_yaw_rate".into(),
                edges: vec![-1.0, -0.5, -0.2, 0.2, 0.5, 1.0],
                values: errors,
            },
        ]
    }

    fn build(&self, ctx: &BuildContext<'_>) -> anyhow::Result<TaskBuild> {
        let cfg: StylizedLocoConfig = toml::Value::Table(ctx.config.clone())
            .try_into()
            .map_err(|e| anyhow::anyhow!("config section `task` of stylized_loco is invalid: {e}"))?;
        cfg.validate()?;
        let located = LocatedStyle::choose(&cfg.style, &cfg.style_dir)?;
        let skills = located.skill_config(ctx.assets.root())?;
        let options = match ctx.profile {
            Profile::Paper => LibraryOptions::default(),
            Profile::Official => LibraryOptions::official("styleloco"),
        };
        let lib = Arc::new(MotionLib::from_skill_config(&skills, options)?);
        let rsi = Arc::new(HybridRsi::new(
            lib.clone(),
            "task.reference_probability",
            cfg.reference_probability,
            &[(STYLE_SKILL, 1.0)],
        )?);
        let sampler = CommandSampler::new(&located.style, cfg.command.clone());
        let (reset_cfg, env_cfg) = (ctx.reset.clone(), cfg.clone());
        let make_env = move |_| {
            Ok(Box::new(StyleLocoEnv::new(
                env_cfg.clone(),
                reset_cfg.clone(),
                sampler.clone(),
                Some(rsi.clone()),
            )) as _)
        };
        let r = &cfg.rewards;
        Ok(TaskBuild::new(cfg.episode_length_s, make_env)
            .reward(WeightedReward::new(LinVelTracking::new(r), r.lin_weight))
            .reward(WeightedReward::new(AngVelTracking::new(r), r.ang_weight))
            .observation(CommandObservation, true)
            .style(AmpLayout::StyleLoco, lib)
            .info(INFO_NAMES))
    }
}
