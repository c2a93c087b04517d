//! The off-policy AMP learner (`learn.algorithm = "off_policy"`): vectorized envs feed a replay
//! buffer; twin critics (scalar or C51) learn n-step returns with clipped double-Q, target-policy
//! smoothing and Polyak targets; a deterministic squashed actor follows them with a delay
//! (TD3 / FastTD3); the discriminator trains on replayed policy windows, and the style reward
//! is recomputed from the stored windows whenever a batch is drawn. The task side is the same
//! [`crate::VecEnv`] PPO trains on, so a task crate changes nothing to use it.

mod checkpoint;
mod config;
mod critic;
mod learner;
mod replay;
mod runner;

pub use checkpoint::OffPolicyCheckpoint;
pub use config::{CriticHead, OffPolicyConfig, TwinTarget};
pub use critic::{TwinCritic, ValueHead, softmax};
pub use learner::{Batch, CriticStats, OffPolicyLearner, OffPolicyOptimizers};
pub use replay::{Bootstrap, NStepSample, RowLayout, StepRecord, Transitions};
pub use runner::{OffPolicyRunner, OffPolicyState, action_range};

/// The replay buffer's file beside the final checkpoint of a run.
pub const REPLAY_FILE: &str = "replay.bin";
