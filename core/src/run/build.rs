//! From settings to a ready environment: robot model, task, reward terms, motion expert.

use super::RunSettings;
use crate::env::{MotionExpert, TaskVecEnv};
use crate::rewards::{JointLimits, regularization_rewards};
use crate::task::{BuildContext, NUM_JOINTS, Task, TaskBuild, WeightedReward};
use physhsi_assets::Assets;
use physhsi_learn::env::ExpertSource;
use physhsi_motion::windows::WindowConfig;
use physhsi_sim::{G1Model, ModelOptions};
use std::sync::Arc;

/// A task's environment and the reference-motion source for its discriminator.
pub struct BuiltTask {
    /// The batched environment.
    pub env: TaskVecEnv,
    /// Expert windows (present when the task has discriminator features).
    pub expert: Option<Box<dyn ExpertSource>>,
}

fn joint_limits(model: &G1Model) -> JointLimits {
    let mut velocity = [0.0; NUM_JOINTS];
    for (v, j) in velocity.iter_mut().zip(model.joints()) {
        *v = j.velocity_limit;
    }
    JointLimits {
        pos_lower: model.lower_limits(),
        pos_upper: model.upper_limits(),
        velocity,
        effort: model.effort_limits(),
        kp: model.kp(),
    }
}

/// Loads the robot model and builds `task` on it with `settings`.
pub(crate) fn model_and_task(
    task: &dyn Task,
    settings: &RunSettings,
    assets: &Assets,
) -> anyhow::Result<(Arc<G1Model>, TaskBuild)> {
    let model = G1Model::load(assets, &ModelOptions::default())?;
    let ctx = BuildContext {
        profile: settings.profile,
        config: &settings.task,
        assets,
        model: &model,
        reset: &settings.env.reset,
    };
    let build = task.build(&ctx)?;
    Ok((model, build))
}

/// Loads the robot, builds the task and joins them into a [`TaskVecEnv`]. The learner's reward
/// weights (`learn.reward.weights`) are filled from the task's and the regularization terms.
pub fn build_task(task: &dyn Task, settings: &mut RunSettings, assets: &Assets) -> anyhow::Result<BuiltTask> {
    let (model, mut build) = model_and_task(task, settings, assets)?;
    let mut rewards: Vec<WeightedReward> = std::mem::take(&mut build.rewards);
    settings.tracking.validate()?;
    rewards.extend(settings.tracking.term());
    rewards.extend(regularization_rewards(&settings.regularization, Arc::new(joint_limits(&model))));
    settings.learn.reward.weights = rewards.iter().map(|w| (w.term.name().to_string(), w.weight)).collect();
    let expert: Option<Box<dyn ExpertSource>> = match (&build.amp_layout, &build.motion) {
        (Some(layout), Some(lib)) => {
            let cfg = WindowConfig { window: settings.env.amp_window, ..WindowConfig::release(*layout) };
            Some(Box::new(MotionExpert::new(lib, cfg)?))
        }
        (Some(_), None) => anyhow::bail!("the task declares discriminator features but no reference motions"),
        _ => None,
    };
    let mut env = TaskVecEnv::new(
        build,
        rewards,
        model,
        settings.sim.clone(),
        settings.randomization.clone(),
        settings.env.clone(),
        settings.observation.clone(),
    )?;
    if settings.learn.reference_actions.weight > 0.0 {
        env.offer_reference_actions()?;
    }
    Ok(BuiltTask { env, expert })
}
