//! N worlds stepped in parallel with rayon, deterministic whatever the thread count.
//!
//! Worlds are independent and each env owns its RNG stream (ChaCha8 seeded with the run seed,
//! stream = env index), so the result of a step never depends on which thread ran which env.
//! Blown-up envs are flagged, counted and reset to the default state inside the step.

use crate::config::SimConfig;
use crate::error::{Result, SimError};
use crate::model::{G1Model, JointArray};
use crate::randomization::DomainRandomization;
use crate::world::{StepHealth, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Counters of a batch since its creation.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct BatchStats {
    /// Control steps taken, summed over envs.
    pub env_steps: u64,
    /// Blow-ups, summed over envs.
    pub blow_ups: u64,
    /// Blow-ups by reason ([`crate::BlowUp::name`]).
    pub blow_ups_by_reason: BTreeMap<&'static str, u64>,
}

/// A batch of worlds with their RNG streams.
pub struct SimBatch {
    worlds: Vec<World>,
    rngs: Vec<ChaCha8Rng>,
    stats: BatchStats,
}

/// The RNG stream of env `index` for run `seed`.
pub fn env_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

impl SimBatch {
    /// `num_envs` worlds sharing `model`, each with its RNG stream from `seed`.
    pub fn new(model: Arc<G1Model>, cfg: &SimConfig, num_envs: usize, seed: u64) -> Result<SimBatch> {
        if num_envs == 0 {
            return Err(SimError::config("num_envs", 0, "at least 1 env"));
        }
        let worlds = (0..num_envs).map(|_| World::new(model.clone(), cfg)).collect::<Result<Vec<_>>>()?;
        Ok(SimBatch {
            worlds,
            rngs: (0..num_envs).map(|i| env_rng(seed, i)).collect(),
            stats: BatchStats::default(),
        })
    }

    /// Number of envs.
    pub fn len(&self) -> usize {
        self.worlds.len()
    }

    /// Always `false` (a batch has at least one env); for clippy's `len` convention.
    pub fn is_empty(&self) -> bool {
        self.worlds.is_empty()
    }

    /// The worlds.
    pub fn worlds(&self) -> &[World] {
        &self.worlds
    }

    /// The worlds, mutably (scene setup, state writes for any subset of envs).
    pub fn worlds_mut(&mut self) -> &mut [World] {
        &mut self.worlds
    }

    /// One env's world and its RNG stream.
    pub fn env_mut(&mut self, index: usize) -> Option<(&mut World, &mut ChaCha8Rng)> {
        self.worlds.get_mut(index).zip(self.rngs.get_mut(index))
    }

    /// Counters since creation.
    pub fn stats(&self) -> &BatchStats {
        &self.stats
    }

    /// Draws new episode parameters for the envs in `envs` from their own streams and applies
    /// them.
    pub fn randomize(&mut self, dr: &DomainRandomization, envs: &[usize]) -> Result<()> {
        dr.validate()?;
        let n = self.len();
        for &i in envs {
            let (world, rng) = self
                .env_mut(i)
                .ok_or_else(|| SimError::input("env index", format!("{i} (the batch has {n} envs)")))?;
            let params = dr.sample(world.model(), rng);
            world.set_episode_params(&params)?;
        }
        Ok(())
    }

    /// One control step of every env, in parallel on the current rayon pool. Returns each env's
    /// health; a blown-up env has already been reset to the default state when this returns.
    pub fn step(&mut self, actions: &[JointArray]) -> Result<Vec<StepHealth>> {
        if actions.len() != self.worlds.len() {
            return Err(SimError::input(
                "actions",
                format!("{} actions for {} envs", actions.len(), self.worlds.len()),
            ));
        }
        let health: Vec<StepHealth> = self
            .worlds
            .par_iter_mut()
            .zip(actions.par_iter())
            .map(|(w, a)| {
                let h = w.step(a);
                if !h.is_ok() {
                    w.reset_to_default();
                }
                h
            })
            .collect();
        self.stats.env_steps += health.len() as u64;
        for h in &health {
            if let StepHealth::BlownUp(b) = h {
                self.stats.blow_ups += 1;
                *self.stats.blow_ups_by_reason.entry(b.name()).or_insert(0) += 1;
            }
        }
        Ok(health)
    }
}
