//! Observation building blocks shared by every task: the paper's 108-D proprioception, its
//! noise model, the observation history, and the policy-input builder that lays them out for
//! the actor and the critic, with its settings (`[observation]`).
//!
//! Training and deployment both build the policy input with these functions from a
//! [`Snapshot`](crate::task::Snapshot), so the two paths cannot disagree.

mod config;
mod history;
mod policy_input;
mod proprio;

pub use config::ObservationConfig;
pub use history::ObsHistory;
pub use policy_input::{InputSources, InputTerm, ObjectSource, PolicyInput};
pub use proprio::{PROPRIO_DIM, ProprioConfig, ProprioNoise, proprio_schema, write_proprio};
