//! What a task is: the [`Task`] trait, its building blocks ([`Reward`], and the snapshot they
//! read) and the registry that finds tasks by name.
//!
//! A task crate implements [`Task`] and registers it with [`register_task!`](crate::register_task);
//! nothing in `core` names any task.

mod registry;
mod reward;
mod snapshot;
#[cfg(any(test, feature = "test-support"))]
pub mod test_support;

pub use registry::{TaskRegistration, UnknownTask, duplicate_names, find_task, registered_tasks};
pub use reward::{Reward, RewardGroup, WeightedReward};
pub use snapshot::{
    BaseState, ContactForces, JointVec, KeyLinks, NUM_JOINTS, ObjectSnapshot, Pose, Snapshot,
};

use crate::profile::Profile;

/// A trainable skill, registered with the framework.
pub trait Task: Send + Sync {
    /// The task's own config section (`[task]`) with the defaults of `profile`. Every key a user
    /// may set must be present here: the layered config rejects unknown keys.
    fn default_config(&self, profile: Profile) -> toml::Table;
}
