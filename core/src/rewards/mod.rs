//! Reward terms shared by every task: the regularization reward r_R of the paper's table
//! "Regularization Reward Functions" (spec §4.1). Task-specific terms live in the task crates.

mod regularization;

pub use regularization::{JointLimits, RegularizationConfig, RegularizationTerm, regularization_rewards};
