//! The ground stylized_loco walks on (`[task.terrain]`): the release's rough terrain (spec
//! §6.3, ±3.5 cm relief at 0.2-m spacing, a fresh map every episode; see
//! [`physhsi_core::sim::terrain`] for what matches the release and what does not) or the flat
//! plane its `play.py` uses.

use physhsi_core::sim::World;
use physhsi_core::sim::terrain::RoughTerrain;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// `[task.terrain]`: `kind = "rough"` with the rough-ground settings beside it, or
/// `kind = "plane"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TerrainConfig {
    /// The flat plane z = 0.
    Plane,
    /// A rough height map, drawn afresh at every reset (release training).
    Rough(RoughTerrain),
}

impl Default for TerrainConfig {
    fn default() -> Self {
        TerrainConfig::Rough(RoughTerrain::default())
    }
}

/// The deepest penetration a start on rough ground is lifted out of (m): the relief plus a
/// margin.
const MAX_START_LIFT_M: f32 = 0.1;

impl TerrainConfig {
    /// Checks the rough-ground settings; errors name the key.
    pub fn validate(&self) -> anyhow::Result<()> {
        match self {
            TerrainConfig::Plane => Ok(()),
            TerrainConfig::Rough(rough) => Ok(rough.validate("task.terrain")?),
        }
    }

    /// Lays this episode's ground under `world`: a fresh rough map from its own stream seeded
    /// by `rng`, or the plane.
    pub fn lay(&self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let map = match self {
            TerrainConfig::Plane => None,
            TerrainConfig::Rough(rough) => {
                let mut own = ChaCha8Rng::seed_from_u64(rng.random());
                Some((Arc::new(rough.draw(&mut own)), rough.friction))
            }
        };
        Ok(world.set_terrain(map)?)
    }

    /// After the start state is written: lifts the robot out of rough ground it was placed
    /// into (a start pose is made for the plane). A start that would need more than
    /// [`MAX_START_LIFT_M`] is left where it is, with a warning: the solver pushes it out.
    pub fn lift_start(&self, world: &mut World) {
        if matches!(self, TerrainConfig::Rough(_))
            && let Err(e) = world.lift_out_of_scene(MAX_START_LIFT_M)
        {
            tracing::warn!("start on rough ground not lifted: {e}");
        }
    }
}
