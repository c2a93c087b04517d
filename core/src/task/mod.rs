//! What a task is: the [`Task`] factory (registered by name), the per-environment [`TaskEnv`],
//! and their building blocks — [`Observation`], [`Reward`], [`Mask`] and the [`Snapshot`] they
//! all read.
//!
//! A task crate implements [`Task`] and registers it with
//! [`register_task!`](crate::register_task); nothing in `core` names any task. Everything the
//! generic training, evaluation and deployment loops need from a task comes through these traits.

pub mod kit;
mod mask;
mod observation;
mod registry;
pub mod reset;
mod reward;
mod snapshot;
mod term_masks;
#[cfg(any(test, feature = "test-support"))]
pub mod test_support;

pub use mask::{
    EstimateState, Mask, ObjectEstimate, estimate_in_base, masked_object_observation, object_observation,
};
pub use observation::{MaskFactory, ObsSchema, ObsSlice, Observation, ObservationList, ObservedObject};
pub use registry::{TaskRegistration, UnknownTask, duplicate_names, find_task, registered_tasks};
pub use reward::{Reward, RewardGroup, WeightedReward};
pub use snapshot::{
    BaseState, ContactForces, JointVec, KeyLinks, NUM_JOINTS, ObjectSnapshot, Pose, ReferencePelvis,
    ReferenceTarget, Snapshot,
};

use crate::profile::Profile;
use physhsi_assets::Assets;
use physhsi_motion::features::{AmpLayout, ObjectPose};
use physhsi_motion::library::MotionLib;
use physhsi_sim::{DefaultPose, G1Model, World};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// A trainable skill, registered with the framework.
pub trait Task: Send + Sync {
    /// The task's own config section (`[task]`) with the defaults of `profile`. Every key a user
    /// may set must be present: the layered config rejects unknown keys.
    fn default_config(&self, profile: Profile) -> anyhow::Result<toml::Table>;

    /// Builds the task for one run from its effective config section.
    fn build(&self, ctx: &BuildContext<'_>) -> anyhow::Result<TaskBuild>;

    /// `key=value` overrides of other sections' defaults that this task needs under
    /// `profile` (e.g. the release's per-task style weight `learn.reward.style.value`). They are
    /// laid over the profile defaults before a config file and `--set`, so users still win.
    fn default_overrides(&self, profile: Profile) -> Vec<String> {
        let _ = profile;
        Vec::new()
    }

    /// `key=value` overrides that turn a training config into the evaluation protocol for
    /// `scenes` (e.g. starts from the default pose, the scene distribution to draw from).
    fn evaluation_overrides(&self, scenes: SceneSet) -> Vec<String> {
        let _ = scenes;
        Vec::new()
    }

    /// `key=value` overrides, laid after [`Task::evaluation_overrides`], that make every
    /// evaluation episode start from a reference state of the task's clips instead of the
    /// default pose (`physhsi run <task> --mode eval --starts reference`: can the policy finish
    /// the skill from where the data is?). `None` for a task without reference-state starts.
    fn reference_start_overrides(&self) -> Option<Vec<String>> {
        None
    }

    /// The reference-motion styles the task offers (`physhsi list` shows them, `--style
    /// <name>` picks one). Default: none.
    fn styles(&self) -> Vec<TaskStyle> {
        Vec::new()
    }

    /// Groupings of the evaluation's steps by one of the task's info values, each reported
    /// with the per-bin means of other info values (e.g. the velocity-tracking errors per
    /// commanded-speed bin). Default: none.
    fn info_bins(&self) -> Vec<InfoBins> {
        Vec::new()
    }

    /// Info values that flag, at an episode's end, a stage of the task the episode reached
    /// (1) or not (0), latched by the task (e.g. carry_box's `picked_up`): the evaluation
    /// reports the rate of each over the graded episodes, per seed, beside the success rate
    /// (the paper's real-robot table reports carry_box's pick-up stage apart). Default: none.
    fn stage_successes(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Evaluation steps grouped by the value of one info value ([`Task::info_bins`]).
#[derive(Debug, Clone, PartialEq)]
pub struct InfoBins {
    /// The info value the steps are grouped by.
    pub by: String,
    /// Increasing bin edges: bin k holds `edges[k] ≤ v < edges[k + 1]`, the last bin also its
    /// upper edge; steps outside every bin are counted apart.
    pub edges: Vec<f32>,
    /// The info values averaged in each bin.
    pub values: Vec<String>,
}

/// A named reference-motion style of a task ([`Task::styles`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TaskStyle {
    /// The name `--style` takes.
    pub name: String,
    /// One line about it.
    pub description: String,
    /// The `key=value` overrides that pick it, laid before the command line's `--set`.
    pub overrides: Vec<String>,
}

/// The scene distributions of the paper's evaluation (§V-A).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum SceneSet {
    /// Scene settings taken from the dataset clips.
    InDistribution,
    /// The whole task space, sampled uniformly.
    Full,
}

impl SceneSet {
    /// The config name (`in_distribution`, `full`).
    pub fn as_str(self) -> &'static str {
        match self {
            SceneSet::InDistribution => "in_distribution",
            SceneSet::Full => "full",
        }
    }
}

/// Makes the per-environment part of a task for env `index`.
pub type EnvFactory = dyn Fn(usize) -> anyhow::Result<Box<dyn TaskEnv>> + Send + Sync;

/// What a task is given to build itself.
pub struct BuildContext<'a> {
    /// The run's profile.
    pub profile: Profile,
    /// The effective `[task]` section (defaults, file and `--set` merged).
    pub config: &'a toml::Table,
    /// The shared data folder.
    pub assets: &'a Assets,
    /// The robot model.
    pub model: &'a Arc<G1Model>,
    /// Initial-state randomization (`[env.reset]`), for the task's resets.
    pub reset: &'a reset::ResetConfig,
}

/// Everything the generic loops need from a task for one run. Task crates build it with
/// [`TaskBuild::new`] and the methods that add the optional parts, so that a part added to
/// core later (with its default) does not break them; core reads the fields.
#[non_exhaustive]
pub struct TaskBuild {
    /// Episode time limit (s); a time-out is bootstrapped by the learner.
    pub episode_length_s: f32,
    /// Task reward terms with their weights (the regularization terms are added by `core`).
    pub rewards: Vec<WeightedReward>,
    /// The actor's task observation, appended after the proprioception history.
    pub task_observation: Box<dyn Observation>,
    /// Whether the task observation is part of every history slot (paper) or only appended once
    /// for the current step (release).
    pub task_obs_in_history: bool,
    /// Per-frame discriminator features; `None` trains without a style reward.
    pub amp_layout: Option<AmpLayout>,
    /// Reference motions for the discriminator and reference-state initialization.
    pub motion: Option<Arc<MotionLib>>,
    /// Names of the per-step info values ([`TaskEnv::info`]), e.g. `success`.
    pub info_names: Vec<String>,
    /// Creates the per-environment part of the task for env `index` (with the masks of the
    /// objects the task observation's terms declare, [`TaskBuild::observation`]).
    pub make_env: Box<EnvFactory>,
    /// The task's own factory, before [`TaskBuild::observation`] wrapped it.
    unmasked_env: Option<Arc<EnvFactory>>,
    /// The PD target pose of a zero action (the standing pose unless the task names another).
    pub default_pose: DefaultPose,
}

impl TaskBuild {
    /// A task whose episodes last `episode_length_s` s and whose per-env part `make_env` makes
    /// (for env `index`); no task reward, no task observation, no discriminator, no info values
    /// until the methods below add them.
    pub fn new(
        episode_length_s: f32,
        make_env: impl Fn(usize) -> anyhow::Result<Box<dyn TaskEnv>> + Send + Sync + 'static,
    ) -> Self {
        Self {
            episode_length_s,
            rewards: Vec::new(),
            task_observation: Box::new(NoTaskObservation),
            task_obs_in_history: false,
            amp_layout: None,
            motion: None,
            info_names: Vec::new(),
            make_env: Box::new(make_env),
            unmasked_env: None,
            default_pose: DefaultPose::Standing,
        }
    }

    /// The PD target pose of a zero action, and the pose default resets start from (the
    /// release's standup uses the seated pose, paper table "Default Pose").
    pub fn default_pose(mut self, pose: DefaultPose) -> Self {
        self.default_pose = pose;
        self
    }

    /// Adds a task reward term with its weight.
    pub fn reward(mut self, reward: WeightedReward) -> Self {
        self.rewards.push(reward);
        self
    }

    /// The actor's task observation, stacked in every history slot (`in_history`, the paper) or
    /// appended once for the current step (the release). The objects its terms declare
    /// ([`Observation::objects`]) get a mask of their own in every environment, and are the
    /// objects the per-env part observes.
    pub fn observation(mut self, observation: impl Observation + 'static, in_history: bool) -> Self {
        let objects = observation.objects();
        if !objects.is_empty() || self.unmasked_env.is_some() {
            // Wrap the task's own factory (kept aside, so a second call wraps it afresh).
            let raw = match self.unmasked_env.take() {
                Some(raw) => raw,
                None => Arc::from(self.make_env),
            };
            self.unmasked_env = Some(raw.clone());
            self.make_env = if objects.is_empty() {
                Box::new(move |index| raw(index))
            } else {
                Box::new(move |index| term_masks::TermMaskedEnv::wrap(raw(index)?, &objects))
            };
        }
        self.task_observation = Box::new(observation);
        self.task_obs_in_history = in_history;
        self
    }

    /// Trains with a style reward: the discriminator sees `layout` features of the policy and of
    /// the reference motions `motion`.
    pub fn style(mut self, layout: AmpLayout, motion: Arc<MotionLib>) -> Self {
        self.amp_layout = Some(layout);
        self.motion = Some(motion);
        self
    }

    /// Names of the per-step info values [`TaskEnv::info`] writes.
    pub fn info(mut self, names: impl IntoIterator<Item = impl Into<String>>) -> Self {
        self.info_names = names.into_iter().map(Into::into).collect();
        self
    }
}

/// The task observation of a task that has none.
pub(crate) struct NoTaskObservation;

impl Observation for NoTaskObservation {
    fn schema(&self) -> ObsSchema {
        ObsSchema::default()
    }

    fn write(&self, _s: &Snapshot, _objects: &[ObjectEstimate], _out: &mut Vec<f32>) {}
}

/// Why an episode ended early.
pub type Termination = &'static str;

/// The per-environment part of a task: scene, resets, perception model, termination and info.
pub trait TaskEnv: Send {
    /// Adds the task's scene objects to a fresh world (called once per world).
    fn build_scene(&mut self, world: &mut World) -> anyhow::Result<()>;

    /// Starts an episode: places the robot (default pose or a reference state) and randomizes
    /// the scene. The world's actuator delay buffer is reset by the caller afterwards.
    fn reset(&mut self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()>;

    /// The scene objects the task observation reads, in order, each with its mask. Default:
    /// none. A task whose observation terms declare their objects ([`Observation::objects`],
    /// the kit's terms do) leaves this alone: the env then reports the terms' objects here.
    fn observed_objects(&mut self) -> Vec<(&str, &mut dyn Mask)> {
        Vec::new()
    }

    /// The object the discriminator features include (pose in world), if the layout has one.
    fn amp_object(&self, s: &Snapshot) -> Option<ObjectPose>;

    /// The goal marker the discriminator's stand-up marker switch reads (world position), if
    /// the task has one (default `None`).
    fn amp_marker(&self, s: &Snapshot) -> Option<physhsi_math::Vec3> {
        let _ = s;
        None
    }

    /// Called once per control step with the state the step reached, before its rewards,
    /// termination and success test are read: the place for per-episode stage memory (e.g.
    /// "has stood up"). Default: nothing.
    fn advance(&mut self, s: &Snapshot) {
        let _ = s;
    }

    /// The stage of the task the episode has reached, after [`TaskEnv::advance`] (e.g. 0 while
    /// walking to a bed and sitting on it, 1 once seated, when lying down is rewarded). The env
    /// writes it into [`Snapshot::stage`] before the rewards are computed. Default: 0, a task
    /// without stages.
    fn stage(&self) -> u32 {
        0
    }

    /// Values published to the rewards and observation terms as [`Snapshot::task_state`],
    /// after [`TaskEnv::advance`] and at an episode start: per-episode task inputs that are no
    /// scene object, such as a velocity command the env samples and resamples. Default: none.
    fn task_state(&self) -> Vec<f32> {
        Vec::new()
    }

    /// `Some(reason)` when the episode must end now (not the time-out).
    fn termination(&self, s: &Snapshot) -> Option<Termination>;

    /// Writes the per-step info values named in [`TaskBuild::info_names`].
    fn info(&self, s: &Snapshot, out: &mut [f32]);

    /// The task's success test (paper appendix "Success Rate Evaluation") on the state an
    /// episode ends in; `None` for a task without one. Training logs and the evaluation grade
    /// episodes with it.
    fn success(&self, s: &Snapshot) -> Option<bool> {
        let _ = s;
        None
    }

    /// The clip (index in the task's motion library) this episode re-enacts and the clip time
    /// it started at: a reference-state start, or a default start whose scene is placed as a
    /// clip has it at that time. `None` (the default) when the episode follows no clip. The
    /// reference-tracking shaping term (`[rewards.tracking]`) follows it from there.
    fn tracked_clip(&self) -> Option<(usize, f32)> {
        None
    }

    /// Whether the running episode started from a reference state (RSI) rather than the
    /// default start; the training success rate counts only default starts, as the
    /// evaluation does.
    fn started_from_reference(&self) -> bool {
        false
    }
}
