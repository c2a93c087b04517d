//! Reward terms shared by every task: the regularization reward r_R of the paper's table
//! "Regularization Reward Functions" (spec §4.1), and the optional reference-tracking shaping
//! term. Task-specific terms live in the task crates.

mod regularization;
mod tracking;

pub use regularization::{JointLimits, RegularizationConfig, RegularizationTerm, regularization_rewards};
pub use tracking::{ReferenceTracking, TRACKING_TERM, TrackingConfig};
