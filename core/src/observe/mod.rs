//! Observation building blocks shared by every task: the paper's 108-D proprioception, its
//! noise model and the observation history.
//!
//! Training and deployment both build the policy input with these functions from a
//! [`Snapshot`](crate::task::Snapshot), so the two paths cannot disagree.

mod history;
mod proprio;

pub use history::ObsHistory;
pub use proprio::{PROPRIO_DIM, ProprioConfig, ProprioNoise, proprio_schema, write_proprio};
