//! Rough ground: a square height map around the env origin, drawn per episode, as the
//! release's stylized-locomotion terrain (spec §6.3: `random_uniform_terrain`, heights
//! U(−0.035, 0.035) m in 0.005-m steps at 0.2-m spacing, friction 0.8 / 0.7).
//!
//! What is the same as the release: the height distribution, its quantization and its spacing
//! (the release draws at 0.2 m and interpolates linearly onto a 0.1-m grid, which is the same
//! piecewise-linear surface up to the triangulation). What differs: the release turns its grid
//! into a mesh simplified with Delatin at max_error 0.1 m, more than the ±3.5 cm relief, so its
//! collision mesh is probably much flatter than this one (spec §6.3, not verified); rapier has
//! one friction coefficient, so the terrain takes the static 0.8. Each episode gets a fresh map
//! (the release places a robot on a random tile at every reset); it is `size_m` wide so a robot
//! walking a whole episode stays on it, and the plane under it catches one that leaves it.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};

/// How rough ground is drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughTerrain {
    /// Edge length of the square map, centred on the env origin (m). 40 m holds a 15-s episode
    /// at the fastest command (1.13 m/s) in any direction.
    pub size_m: f32,
    /// Spacing of the height samples (m); release 0.2 (its down-sampled grid).
    pub cell_m: f32,
    /// Lowest and highest height (m); release −0.035, 0.035.
    pub height_range_m: [f32; 2],
    /// Heights are multiples of this step (m); release 0.005.
    pub height_step_m: f32,
    /// Friction coefficient of the terrain; the release's static 0.8 (its dynamic 0.7 has no
    /// counterpart in rapier's single coefficient).
    pub friction: f32,
}

impl Default for RoughTerrain {
    fn default() -> Self {
        Self {
            size_m: 40.0,
            cell_m: 0.2,
            height_range_m: [-0.035, 0.035],
            height_step_m: 0.005,
            friction: 0.8,
        }
    }
}

impl RoughTerrain {
    /// Checks the settings; `section` names where they were read (e.g. `task.terrain.rough`).
    pub fn validate(&self, section: &str) -> Result<()> {
        let bad = |field: &str, value: String, want: &str| {
            Err(SimError::config(&format!("{section}.{field}"), value, want))
        };
        if !(self.cell_m.is_finite() && self.cell_m >= 0.01) {
            return bad("cell_m", self.cell_m.to_string(), "at least 0.01 m");
        }
        if !(self.size_m.is_finite() && self.size_m >= 2.0 * self.cell_m && self.size_m <= 1000.0) {
            return bad("size_m", self.size_m.to_string(), "between two cells and 1000 m");
        }
        let [lo, hi] = self.height_range_m;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi && lo.abs().max(hi.abs()) <= 1.0) {
            return bad("height_range_m", format!("{:?}", self.height_range_m), "lo ≤ hi within ±1 m");
        }
        if !(self.height_step_m.is_finite() && self.height_step_m > 0.0) {
            return bad("height_step_m", self.height_step_m.to_string(), "a positive step");
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", self.friction.to_string(), "a non-negative coefficient");
        }
        Ok(())
    }

    /// A fresh map: every sample drawn uniformly from the steps `lo, lo + step, …, ≤ hi`.
    pub fn draw(&self, rng: &mut impl Rng) -> HeightMap {
        let per_side = (self.size_m / self.cell_m).round() as usize + 1;
        let [lo, hi] = self.height_range_m;
        let levels = ((hi - lo) / self.height_step_m + 1e-4).floor() as u32 + 1;
        let heights = (0..per_side * per_side)
            .map(|_| lo + rng.random_range(0..levels) as f32 * self.height_step_m)
            .collect();
        HeightMap { cell_m: self.cell_m, per_side, heights }
    }
}

/// A square grid of heights centred on the origin: sample (ix, iy) lies at
/// x = (ix − (n − 1)/2)·cell, y = (iy − (n − 1)/2)·cell; the surface is linear over the two
/// triangles of each cell.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    /// Spacing of the samples (m).
    pub cell_m: f32,
    /// Samples per side, n.
    pub per_side: usize,
    /// Heights (m), row-major: index `iy · n + ix`.
    pub heights: Vec<f32>,
}

impl HeightMap {
    /// Edge length of the map (m).
    pub fn size_m(&self) -> f32 {
        (self.per_side - 1) as f32 * self.cell_m
    }

    /// Lowest and highest sample.
    pub fn range(&self) -> (f32, f32) {
        self.heights.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), h| (a.min(*h), b.max(*h)))
    }

    /// The sample at grid index (ix, iy).
    pub fn sample(&self, ix: usize, iy: usize) -> f32 {
        self.heights[iy * self.per_side + ix]
    }

    /// The world position of sample (ix, iy).
    pub fn sample_xy(&self, ix: usize, iy: usize) -> (f32, f32) {
        let half = self.size_m() / 2.0;
        (ix as f32 * self.cell_m - half, iy as f32 * self.cell_m - half)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn heights_are_the_release_levels_and_each_level_is_drawn() {
        let map = RoughTerrain::default().draw(&mut rand_chacha::ChaCha8Rng::seed_from_u64(3));
        assert_eq!((map.per_side, map.size_m()), (201, 40.0));
        let mut counts = [0usize; 15];
        for h in &map.heights {
            let level = (h + 0.035) / 0.005;
            assert!((level - level.round()).abs() < 1e-3, "{h} is not on a 5-mm step");
            counts[level.round() as usize] += 1;
        }
        // 40 401 samples over 15 levels: each near 2 693 (±4 σ ≈ ±200).
        assert!(counts.iter().all(|c| (2_493..=2_893).contains(c)), "{counts:?}");
        let (lo, hi) = map.range();
        assert!((lo + 0.035).abs() < 1e-6 && (hi - 0.035).abs() < 1e-6);
        assert_eq!(map.sample_xy(0, 200), (-20.0, 20.0));
    }

    #[test]
    fn bad_settings_name_the_field() {
        for (t, field) in [
            (RoughTerrain { cell_m: 0.0, ..Default::default() }, "t.cell_m"),
            (RoughTerrain { size_m: 0.1, ..Default::default() }, "t.size_m"),
            (RoughTerrain { height_range_m: [0.1, -0.1], ..Default::default() }, "t.height_range_m"),
            (RoughTerrain { height_step_m: 0.0, ..Default::default() }, "t.height_step_m"),
            (RoughTerrain { friction: f32::NAN, ..Default::default() }, "t.friction"),
        ] {
            let err = t.validate("t").expect_err("refused").to_string();
            assert!(err.contains(field), "{err}");
        }
    }
}
