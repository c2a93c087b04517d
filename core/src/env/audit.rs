//! The per-step reward audit log: for each recorded env and control step, the [`Snapshot`] the
//! reward terms were computed on and every term's unweighted value and weight, written as JSON
//! on `/audit/step` (schema `physhsi.StepAudit`, a JSON Schema stored in the MCAP file), so that
//! anyone can recompute every term from the logged state (`docs/recording.md`).
//!
//! A step whose physics blew up has no entry: its state is not finite and it earns no reward.

use crate::task::Snapshot;
use physhsi_learn::env::RewardGroup;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The schema name of [`StepAudit`] messages.
pub const SCHEMA_NAME: &str = "physhsi.StepAudit";

/// One env's control step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct StepAudit {
    /// Environment index.
    pub env: usize,
    /// Control steps since the recording began (the message time is this × 0.02 s).
    pub recording_step: u64,
    /// The state after the step: what every term below was computed from.
    pub snapshot: Snapshot,
    /// Every reward term of the env, in column order.
    pub terms: Vec<AuditTerm>,
    /// Why the episode ended at this step (`time_out` or the task's termination), if it did.
    pub end_reason: Option<String>,
}

/// One reward term's value at a step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct AuditTerm {
    /// The term's name (as in the training log).
    pub name: String,
    /// `task` or `regularization`.
    pub group: String,
    /// Unweighted value (0 where the term was not finite; the training log counts those).
    pub value: f32,
    /// The configured weight (before the composition's dt and group factors).
    pub weight: f32,
}

/// The JSON Schema of [`StepAudit`].
pub fn schema() -> physhsi_record::Result<physhsi_record::JsonSchema> {
    physhsi_record::JsonSchema::derive::<StepAudit>(SCHEMA_NAME)
}

/// The group's name in the log.
pub fn group_name(group: RewardGroup) -> &'static str {
    match group {
        RewardGroup::Task => "task",
        RewardGroup::Regularization => "regularization",
    }
}
