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

/// Which ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GroundKind {
    /// The flat plane z = 0.
    Plane,
    /// A rough height map, drawn afresh at every reset.
    Rough,
}

/// `[task.terrain]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainConfig {
    /// `rough` (release training) or `plane`.
    pub kind: GroundKind,
    /// How the rough ground is drawn (used when `kind = "rough"`).
    pub rough: RoughTerrain,
}

impl Default for TerrainConfig {
    fn default() -> Self {
        Self { kind: GroundKind::Rough, rough: RoughTerrain::default() }
    }
}

/// The deepest penetration a start on rough ground is lifted out of (m): the relief plus a
/// margin.
const MAX_START_LIFT_M: f32 = 0.1;

impl TerrainConfig {
    /// Checks the rough-ground settings; errors name the key.
    pub fn validate(&self) -> anyhow::Result<()> {
        Ok(self.rough.validate("task.terrain.rough")?)
    }

    /// Lays this episode's ground under `world`: a fresh rough map from its own stream seeded
    /// by `rng`, or the plane.
    pub fn lay(&self, world: &mut World, rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let map = match self.kind {
            GroundKind::Plane => None,
            GroundKind::Rough => {
                let mut own = ChaCha8Rng::seed_from_u64(rng.random());
                Some((Arc::new(self.rough.draw(&mut own)), self.rough.friction))
            }
        };
        Ok(world.set_terrain(map)?)
    }

    /// After the start state is written: lifts the robot out of rough ground it was placed
    /// into (a start pose is made for the plane). A start that would need more than
    /// [`MAX_START_LIFT_M`] is left where it is, with a warning: the solver pushes it out.
    pub fn lift_start(&self, world: &mut World) {
        if self.kind == GroundKind::Rough
            && let Err(e) = world.lift_out_of_scene(MAX_START_LIFT_M)
        {
            tracing::warn!("start on rough ground not lifted: {e}");
        }
    }
}
