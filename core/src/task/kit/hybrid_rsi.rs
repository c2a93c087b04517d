//! Hybrid reference-state initialization (paper §III-B, spec §5.1): each reset starts from a
//! reference state with a fixed probability, else from the task's default pose.

use physhsi_motion::library::MotionLib;
use physhsi_motion::rsi::{RsiSampler, RsiState};
use rand::Rng;
use std::sync::Arc;

/// The hybrid choice and the reference-state sampler it draws from.
#[derive(Debug, Clone)]
pub struct HybridRsi {
    lib: Arc<MotionLib>,
    sampler: RsiSampler,
    probability: f32,
}

impl HybridRsi {
    /// Reference starts with `probability` (named `key` in errors), their skill drawn by
    /// `skill_weights` (normalized; the release's `skill_init_prob`).
    pub fn new(
        lib: Arc<MotionLib>,
        key: &str,
        probability: f32,
        skill_weights: &[(&str, f32)],
    ) -> anyhow::Result<Self> {
        if !(0.0..=1.0).contains(&probability) {
            anyhow::bail!("{key} = {probability}: expected a probability in [0, 1]");
        }
        let sampler = RsiSampler::new(&lib, skill_weights)
            .map_err(|e| anyhow::anyhow!("reference-state skill weights {skill_weights:?}: {e}"))?;
        Ok(Self { lib, sampler, probability })
    }

    /// The motion library the reference states come from.
    pub fn lib(&self) -> &Arc<MotionLib> {
        &self.lib
    }

    /// A reference state for this reset, or `None` for a default-pose start (one uniform draw
    /// decides; the reference draw follows it).
    pub fn draw(&self, rng: &mut impl Rng) -> Option<RsiState> {
        (rng.random::<f32>() < self.probability).then(|| self.sampler.sample(&self.lib, rng))
    }
}
