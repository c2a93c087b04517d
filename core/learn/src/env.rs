//! The interface between the learner and an environment: a batch of `N` environments stepped
//! together ([`VecEnv`]), what it declares about itself ([`EnvSpec`], [`ObsSchema`]), what a step
//! returns ([`StepOut`]) and where reference motion windows come from ([`ExpertSource`]).

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::linalg::Matrix;

/// One named slice of an observation vector.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ObsSlice {
    /// Name, e.g. `"dof_pos"` or `"history[3].ang_vel"`.
    pub name: String,
    /// Number of values.
    pub len: usize,
}

/// The layout of an observation vector as ordered named slices (stored in checkpoints, so a
/// policy cannot silently be run on a differently laid-out observation).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct ObsSchema {
    /// The slices, in order.
    pub slices: Vec<ObsSlice>,
}

impl ObsSchema {
    /// A schema from `(name, len)` pairs.
    pub fn new<S: Into<String>>(slices: impl IntoIterator<Item = (S, usize)>) -> Self {
        Self { slices: slices.into_iter().map(|(name, len)| ObsSlice { name: name.into(), len }).collect() }
    }

    /// Total width.
    pub fn dim(&self) -> usize {
        self.slices.iter().map(|s| s.len).sum()
    }

    /// Offset and length of the slice called `name`.
    pub fn find(&self, name: &str) -> Option<(usize, usize)> {
        let mut off = 0;
        for s in &self.slices {
            if s.name == name {
                return Some((off, s.len));
            }
            off += s.len;
        }
        None
    }
}

/// The group a reward term belongs to (paper §III-B: r = w^G r^G + w^R r^R + w^S r^S).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RewardGroup {
    /// Task (goal) terms r^G.
    Task,
    /// Regularization terms r^R.
    Regularization,
}

/// A named reward term and its group; its weight comes from the config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardTerm {
    /// Name (the key in `reward.weights`).
    pub name: String,
    /// Its group.
    pub group: RewardGroup,
}

/// What an environment declares about itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvSpec {
    /// Actor (policy) observation layout.
    pub actor_obs: ObsSchema,
    /// Critic (privileged) observation layout; equal to the actor's for a symmetric critic.
    pub critic_obs: ObsSchema,
    /// Action width.
    pub action_dim: usize,
    /// AMP discriminator window layout (the flattened `t*+1` frames), `None` without AMP.
    pub amp_obs: Option<ObsSchema>,
    /// The reward terms, in the column order of [`StepOut::rewards`].
    pub reward_terms: Vec<RewardTerm>,
    /// Names of the per-step info scalars in [`StepOut::info`] (success, failure, …).
    pub info_names: Vec<String>,
    /// Policy step in seconds (0.02 at 50 Hz); the release's composition multiplies weights by it.
    pub dt: f32,
    /// Per action dimension, the `[low, high]` range that reaches every admissible target (for a
    /// joint-position action: the soft joint range in action units); `None` when unbounded.
    /// Learners with squashed (bounded) policies map their output onto it; PPO's Gaussian policy
    /// ignores it, as released.
    #[serde(default)]
    pub action_bounds: Option<Vec<[f32; 2]>>,
}

impl EnvSpec {
    /// What differs between the observation, action and discriminator layouts of `self` and
    /// `other` (`"actor observation"`, `"critic observation"`, `"action width"`,
    /// `"discriminator observation"`); empty when a policy of one runs on the other. Reward terms
    /// and info names are not layouts: a policy runs whatever it was rewarded with.
    pub fn layout_differences(&self, other: &EnvSpec) -> Vec<&'static str> {
        [
            ("actor observation", self.actor_obs == other.actor_obs),
            ("critic observation", self.critic_obs == other.critic_obs),
            ("action width", self.action_dim == other.action_dim),
            ("discriminator observation", self.amp_obs == other.amp_obs),
        ]
        .into_iter()
        .filter(|(_, same)| !same)
        .map(|(what, _)| what)
        .collect()
    }
}

/// How one episode ended: reported by [`VecEnv::step`] for every env whose episode ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSummary {
    /// Env index.
    pub env: usize,
    /// Length in steps.
    pub steps: u32,
    /// The task's success test on the final state (`None`: the task has none).
    pub success: Option<bool>,
    /// The episode started from a reference (motion-clip) state rather than the default start.
    pub reference_start: bool,
    /// Why it ended (`time_out`, `blow_up` or the task's termination reason).
    pub reason: String,
}

/// Observations of the final state of an env whose episode ended in a step (before its reset).
#[derive(Clone, Debug, PartialEq)]
pub struct TerminalObs {
    /// Env index.
    pub env: usize,
    /// Actor observation of the final state.
    pub actor: Vec<f32>,
    /// Critic observation of the final state.
    pub critic: Vec<f32>,
}

/// Per env, the action that follows the reference motion the env's episode re-enacts from the
/// observed state on: what a behaviour-cloning term regresses the policy mean on
/// (`learn.ppo.reference_action_coef`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceActions {
    /// `N × action_dim`; rows of envs without a reference are zero.
    pub actions: Matrix,
    /// Per env: its episode follows a reference, so its row is a label.
    pub present: Vec<bool>,
}

/// Observations of all environments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observations {
    /// Actor observations, `N × actor_dim`.
    pub actor: Matrix,
    /// Critic observations, `N × critic_dim`.
    pub critic: Matrix,
    /// The reference actions for these observations, `None` when the env has no reference
    /// motion to follow. Not written to checkpoints: after a resume from a saved env state the
    /// first step has no labels.
    #[serde(default)]
    pub reference_actions: Option<ReferenceActions>,
}

/// The result of one batched step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepOut {
    /// Observations after the step (for ended envs: the first observation after their reset).
    pub obs: Observations,
    /// Unweighted reward terms, `N × terms`, columns as in [`EnvSpec::reward_terms`].
    pub rewards: Matrix,
    /// Episode ended (termination or time-out) at this step.
    pub dones: Vec<bool>,
    /// Episode was truncated rather than terminated — by the time limit, or by a physics
    /// blow-up (whose garbage state must not count as a failure the policy caused); the learner
    /// bootstraps the value there.
    pub timeouts: Vec<bool>,
    /// Observations of the final state of envs that ended (time-out bootstrapping, L2C2,
    /// off-policy targets). For a blow-up, the last valid state's observations.
    pub terminal_obs: Vec<TerminalObs>,
    /// AMP window ending with the state this step reached (pre-reset for ended envs),
    /// `N × amp_dim`; `None` when the env has no AMP observation.
    pub amp: Option<Matrix>,
    /// Per env: whether its AMP window shows the policy's own behaviour — every frame from the
    /// current episode, none from a blown-up state. An invalid window is kept out of
    /// discriminator training and earns the style reward of an undecided discriminator.
    /// Empty when the env has no AMP observation.
    pub amp_valid: Vec<bool>,
    /// The episodes that ended in this step.
    pub episodes: Vec<EpisodeSummary>,
    /// Per-env info scalars, `N × info_names.len()` (e.g. success 0/1).
    pub info: Matrix,
}

/// Errors an environment reports.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The environment cannot save or restore its state; a resumed run then re-initialises
    /// the environments from the run seed (resume is then not bit-exact).
    #[error("saving/restoring the environment state is not supported: {0}")]
    StateUnsupported(String),
    /// Any other failure.
    #[error("{0}")]
    Other(String),
}

/// A batch of environments stepped together.
///
/// Contract: `reset` starts every env from scratch with per-env random streams derived from
/// `seed` and the env index; `step` takes `N × action_dim` actions, resets ended envs itself
/// and reports what happened. Everything must be deterministic given the seed and the actions.
pub trait VecEnv {
    /// What the env declares about itself (constant over its lifetime).
    fn spec(&self) -> EnvSpec;
    /// Number of environments `N`.
    fn num_envs(&self) -> usize;
    /// Resets every env and returns their observations.
    fn reset(&mut self, seed: u64) -> Result<Observations, EnvError>;
    /// Steps every env once.
    fn step(&mut self, actions: &Matrix) -> Result<StepOut, EnvError>;
    /// Serialises the full env state (RNG streams included) for bit-exact resume.
    fn save_state(&self) -> Result<Vec<u8>, EnvError>;
    /// Restores a state written by [`VecEnv::save_state`].
    fn load_state(&mut self, bytes: &[u8]) -> Result<(), EnvError>;
    /// The learner reports how many env steps training has taken so far, before each rollout
    /// (curricula that follow training progress; a resumed run reports the restored count).
    /// Evaluation never calls it. The default ignores it.
    fn set_training_progress(&mut self, _env_steps: u64) {}
    /// The share of its step work since the last call that went into physics (the rest being
    /// observations, rewards and resets), for the training time split; `None` when the env
    /// does not measure it (its whole step then counts as simulation).
    fn take_physics_share(&mut self) -> Option<f64> {
        None
    }
}

/// Source of reference (expert) AMP windows, e.g. the motion library.
pub trait ExpertSource {
    /// Draws `n` windows (`n × amp_dim`), using only `rng` for randomness.
    fn sample(&mut self, n: usize, rng: &mut ChaCha8Rng) -> Result<Matrix, EnvError>;
}
