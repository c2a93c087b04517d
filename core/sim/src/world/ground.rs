//! The ground under a world: the plane z = 0 alone, or rough ground (a [`HeightMap`] and its
//! friction) laid over it. With rough ground the plane drops to just below the map's lowest
//! sample, so it touches nothing on the map and only catches a robot that walks off it.

use super::World;
use super::build;
use crate::error::{Result, SimError};
use crate::terrain::HeightMap;
use rapier3d::prelude::*;
use std::sync::Arc;

/// How far below the map's lowest sample the plane lies under rough ground (m).
const PLANE_BELOW_MAP_M: f32 = 0.005;

/// Rough ground as laid in the rapier world.
pub(crate) struct LaidTerrain {
    pub(crate) map: Arc<HeightMap>,
    pub(crate) friction: f32,
    pub(crate) collider: ColliderHandle,
    /// Where the plane lies under it.
    pub(crate) plane_z: f32,
}

fn check(map: &HeightMap, friction: f32) -> Result<()> {
    let n = map.per_side;
    if n < 2 || map.heights.len() != n * n {
        return Err(SimError::input(
            "HeightMap",
            format!("{} heights for {n} samples per side (need n ≥ 2 and n² heights)", map.heights.len()),
        ));
    }
    if !(map.cell_m.is_finite() && map.cell_m > 0.0) || map.heights.iter().any(|h| !h.is_finite()) {
        return Err(SimError::input(
            "HeightMap",
            "the cell size and every height must be finite, the cell > 0",
        ));
    }
    if !(friction.is_finite() && friction >= 0.0) {
        return Err(SimError::input("terrain friction", format!("{friction} is not a non-negative number")));
    }
    Ok(())
}

/// An upper bound of `map`'s surface over the rectangle `[x0, x1] × [y0, y1]`: the highest
/// sample of the cells it touches (the surface is linear over each cell's triangles). `None`
/// when the rectangle lies off the map.
fn terrain_top(map: &HeightMap, [x0, x1]: [f32; 2], [y0, y1]: [f32; 2]) -> Option<f32> {
    let half = map.size_m() / 2.0;
    let last = map.per_side - 1;
    let span = |a: f32, b: f32| -> Option<(usize, usize)> {
        let (lo, hi) = (((a + half) / map.cell_m).floor(), ((b + half) / map.cell_m).ceil());
        (hi >= 0.0 && lo <= last as f32).then(|| (lo.max(0.0) as usize, (hi as usize).min(last)))
    };
    let ((ix0, ix1), (iy0, iy1)) = (span(x0, x1)?, span(y0, y1)?);
    (iy0..=iy1).flat_map(|iy| (ix0..=ix1).map(move |ix| map.sample(ix, iy))).reduce(f32::max)
}

impl World {
    /// Lays rough ground over the plane, replacing any earlier map, or takes it away (`None`).
    /// Refuses a map with the wrong number of heights or a non-finite value.
    pub fn set_terrain(&mut self, terrain: Option<(Arc<HeightMap>, f32)>) -> Result<()> {
        if let Some((map, friction)) = &terrain {
            check(map, *friction)?;
        }
        if let Some(old) = self.terrain.take() {
            self.physics.remove_collider(old.collider);
        }
        let plane_z = match terrain {
            Some((map, friction)) => {
                let collider = build::add_terrain(&mut self.physics, &map, friction);
                let plane_z = map.range().0 - PLANE_BELOW_MAP_M;
                self.terrain = Some(LaidTerrain { map, friction, collider, plane_z });
                plane_z
            }
            None => 0.0,
        };
        if let Some(c) = self.physics.colliders.get_mut(self.ground) {
            c.set_translation_wrt_parent(Vector::new(0.0, 0.0, plane_z));
        }
        Ok(())
    }

    /// The rough ground laid with [`World::set_terrain`], if any.
    pub fn terrain(&self) -> Option<&HeightMap> {
        self.terrain.as_ref().map(|t| t.map.as_ref())
    }

    /// Height of the plane under the world (0, or below the rough ground's lowest sample).
    pub(crate) fn plane_height(&self) -> f32 {
        self.terrain.as_ref().map_or(0.0, |t| t.plane_z)
    }

    /// An upper bound of the rough ground's height over the rectangle `[x0, x1] × [y0, y1]`
    /// ([`terrain_top`]); `None` without rough ground or off the map.
    pub(crate) fn terrain_top_over(&self, x: [f32; 2], y: [f32; 2]) -> Option<f32> {
        terrain_top(&self.terrain.as_ref()?.map, x, y)
    }

    /// Lays the rough ground again after the rapier state was rebuilt (its old collider went
    /// with the old state, so nothing is removed).
    pub(crate) fn relay_terrain(&mut self) {
        if let Some(t) = self.terrain.take() {
            // The map was checked when first laid, so laying it again cannot fail.
            if let Err(e) = self.set_terrain(Some((t.map, t.friction))) {
                tracing::error!("re-laying the terrain after a rebuild: {e}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SimConfig;

    /// A map whose every sample is different: h(ix, iy) = 1 mm·ix + 10 mm·iy.
    fn ramp(n: usize) -> HeightMap {
        let heights = (0..n * n).map(|k| 0.001 * (k % n) as f32 + 0.01 * (k / n) as f32).collect();
        HeightMap { cell_m: 0.5, per_side: n, heights }
    }

    #[test]
    fn the_height_field_stands_up_with_every_sample_at_its_map_position() {
        let mut physics = build::empty_world(&SimConfig::default());
        let map = ramp(7);
        let h = build::add_terrain(&mut physics, &map, 0.8);
        let c = &physics.colliders[h];
        for iy in 0..7 {
            for ix in 0..7 {
                let (x, y) = map.sample_xy(ix, iy);
                let ray =
                    rapier3d::parry::query::Ray::new(Vector::new(x, y, 5.0), Vector::new(0.0, 0.0, -1.0));
                let toi =
                    c.shape().cast_ray(c.position(), &ray, 10.0, true).expect("the ray hits the ground");
                let z = 5.0 - toi;
                assert!(
                    (z - map.sample(ix, iy)).abs() < 1e-5,
                    "sample ({ix}, {iy}) at ({x}, {y}): ground at {z}"
                );
            }
        }
        assert_eq!(c.friction(), 0.8);
    }

    #[test]
    fn the_top_over_a_rectangle_is_the_highest_sample_of_its_cells() {
        // Samples every 0.5 m over [−1.5, 1.5]²; sample (ix, iy) at (−1.5 + 0.5·ix, −1.5 + 0.5·iy).
        let map = ramp(7);
        let h = |ix: usize, iy: usize| 0.001 * ix as f32 + 0.01 * iy as f32;
        // Inside the cell from sample (3, 3) to (4, 4): its highest corner is (4, 4).
        assert_eq!(terrain_top(&map, [0.1, 0.2], [0.1, 0.4]), Some(h(4, 4)));
        // Across two cells in y: up to sample (4, 5).
        assert_eq!(terrain_top(&map, [0.1, 0.2], [0.1, 0.6]), Some(h(4, 5)));
        // Partly off the map: the samples on it; wholly off: none.
        assert_eq!(terrain_top(&map, [1.4, 3.0], [-3.0, -1.4]), Some(h(6, 1)));
        assert_eq!(terrain_top(&map, [2.0, 3.0], [0.0, 0.1]), None);
    }
}
