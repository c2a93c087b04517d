//! Batched sampling of AMP reference windows (spec §3.3): `window` frames of the discriminator
//! features, `policy_dt · s` apart, with one random time-stretch `s` per batch (the release) or
//! per window, from clips drawn over all skills with probability ∝ their weight.
//!
//! Features are precomputed per data frame once ([`MotionLib::frame_features`]); a window frame at
//! a fractional data index is the linear interpolation of the two neighbouring frames' features
//! (the angle feature of the chair layouts with a wrapped difference), exactly as the release
//! samples its expert batches.

use rand::Rng;

use crate::features::AmpLayout;
use crate::interp::lerp_angle;
use crate::library::MotionLib;

/// Whether the random time-stretch is drawn once per batch or once per window.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum StretchPer {
    /// One factor for the whole batch, as the release does (`np.random.uniform` per call).
    #[default]
    Batch,
    /// A fresh factor for every window.
    Window,
}

/// Configuration of the window sampler.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WindowConfig {
    /// Feature layout.
    pub layout: AmpLayout,
    /// Frames per window (t* + 1; the release uses 10).
    pub window: usize,
    /// Policy step between window frames in seconds (0.02 at 50 Hz).
    pub policy_dt: f32,
    /// Time-stretch range (HSI tasks 0.95–1.05, styleloco 0.9–1.1).
    pub stretch: (f32, f32),
    /// When the stretch is drawn.
    pub stretch_per: StretchPer,
}

impl WindowConfig {
    /// The release's configuration for a layout: 10 frames, 0.02 s, stretch 0.95–1.05
    /// (0.9–1.1 for styleloco), one stretch per batch.
    pub fn release(layout: AmpLayout) -> Self {
        let stretch = if layout == AmpLayout::StyleLoco { (0.9, 1.1) } else { (0.95, 1.05) };
        Self { layout, window: 10, policy_dt: 0.02, stretch, stretch_per: StretchPer::Batch }
    }

    /// Values per window (`window × dim`).
    pub fn window_dim(&self) -> usize {
        self.window * self.layout.dim()
    }
}

struct Table {
    features: Vec<f32>,
    frames: usize,
    fps: f32,
}

/// Samples reference windows from a library.
pub struct WindowSampler {
    config: WindowConfig,
    tables: Vec<Table>,
    cumulative: Vec<f64>,
}

impl WindowSampler {
    /// Precomputes the per-frame features of every clip.
    ///
    /// # Errors
    /// If the window is empty, the stretch range is not positive and ordered, or every clip
    /// weight is zero.
    pub fn new(lib: &MotionLib, config: WindowConfig) -> Result<Self, String> {
        if config.window == 0 || !(config.policy_dt.is_finite() && config.policy_dt > 0.0) {
            return Err(format!("window {} frames at {} s is empty", config.window, config.policy_dt));
        }
        let (lo, hi) = config.stretch;
        if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
            return Err(format!("time-stretch range ({lo}, {hi}) must satisfy 0 < lo ≤ hi"));
        }
        let tables = (0..lib.num_clips())
            .map(|i| {
                let c = &lib.lib_clip(i).clip;
                Table { features: lib.frame_features(i, &config.layout), frames: c.frames(), fps: c.fps }
            })
            .collect();
        let mut acc = 0.0;
        let cumulative: Vec<f64> = lib
            .clips()
            .iter()
            .map(|c| {
                acc += f64::from(c.weight);
                acc
            })
            .collect();
        if acc <= 0.0 {
            return Err("every clip weight is zero".into());
        }
        Ok(Self { config, tables, cumulative })
    }

    /// The configuration.
    pub fn config(&self) -> &WindowConfig {
        &self.config
    }

    /// Draws `n` windows into `out` (resized to `n × window × dim`; window-major, frame 0 the
    /// oldest).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R, n: usize, out: &mut Vec<f32>) {
        let dim = self.config.layout.dim();
        let wd = self.config.window_dim();
        out.resize(n * wd, 0.0);
        let (lo, hi) = self.config.stretch;
        let mut stretch = lo + (hi - lo) * rng.random::<f32>();
        let total = *self.cumulative.last().unwrap_or(&1.0);
        let angle = self.config.layout.angle_index();
        for w in out.chunks_exact_mut(wd) {
            if self.config.stretch_per == StretchPer::Window {
                stretch = lo + (hi - lo) * rng.random::<f32>();
            }
            let x = rng.random::<f64>() * total;
            let ci = self.cumulative.partition_point(|&c| c <= x).min(self.tables.len() - 1);
            let t = &self.tables[ci];
            let len = t.frames as f32;
            let spacing = self.config.policy_dt * t.fps * stretch;
            // The release's bound: start fraction ≤ 1 − (window·fps·dt + 2)/len.
            let max_u =
                (1.0 - (self.config.window as f32 * t.fps * self.config.policy_dt + 2.0) / len).max(0.0);
            let start = rng.random::<f32>() * max_u * len;
            let last = t.frames - 1;
            for (k, dst) in w.chunks_exact_mut(dim).enumerate() {
                let f = (start + k as f32 * spacing).min(last as f32);
                let i0 = f as usize;
                let i1 = (i0 + 1).min(last);
                let a = f - i0 as f32;
                let r0 = &t.features[i0 * dim..(i0 + 1) * dim];
                let r1 = &t.features[i1 * dim..(i1 + 1) * dim];
                for ((d, &x0), &x1) in dst.iter_mut().zip(r0).zip(r1) {
                    *d = x0 + (x1 - x0) * a;
                }
                if let Some(j) = angle {
                    dst[j] = lerp_angle(r0[j], r1[j], a);
                }
            }
        }
    }
}
