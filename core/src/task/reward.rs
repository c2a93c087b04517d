//! Reward terms: named functions of a [`Snapshot`], each logged on its own.
//!
//! A task lists its terms with their weights; the learner composes them (paper:
//! `w_G r_G + w_R r_R + w_S r_S`, release: `c r_S + (1 − c) Σ wᵢ dt rᵢ`). Keeping every term a
//! separate object makes each one testable against hand-computed values and lets the runner log
//! every term, unweighted, every iteration.

use super::Snapshot;

pub use physhsi_learn::env::RewardGroup;

/// One reward term.
pub trait Reward: Send + Sync {
    /// Name used in logs and configs (snake_case).
    fn name(&self) -> &str;
    /// Task or regularization.
    fn group(&self) -> RewardGroup;
    /// The unweighted value of the term for this state.
    fn compute(&self, s: &Snapshot) -> f32;
    /// Whether the term reads [`Snapshot::reference`]; the environment fills it only when some
    /// term does (default `false`).
    fn reads_reference(&self) -> bool {
        false
    }
}

/// A reward term with its weight.
pub struct WeightedReward {
    /// The term.
    pub term: Box<dyn Reward>,
    /// Its weight (before any dt scaling the composition mode applies).
    pub weight: f32,
}

impl WeightedReward {
    /// Pairs `term` with `weight`.
    pub fn new(term: impl Reward + 'static, weight: f32) -> Self {
        Self { term: Box::new(term), weight }
    }
}

impl std::fmt::Debug for WeightedReward {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({:?}, weight {})", self.term.name(), self.term.group(), self.weight)
    }
}
