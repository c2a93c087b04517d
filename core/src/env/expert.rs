//! Reference AMP windows from the motion library, as the learner's [`ExpertSource`].

use physhsi_learn::env::{EnvError, ExpertSource};
use physhsi_learn::linalg::Matrix;
use physhsi_motion::library::MotionLib;
use physhsi_motion::windows::{WindowConfig, WindowSampler};
use rand_chacha::ChaCha8Rng;

/// Draws expert windows with the motion crate's sampler (random time-stretch included).
pub struct MotionExpert {
    sampler: WindowSampler,
    dim: usize,
    buf: Vec<f32>,
}

impl MotionExpert {
    /// Precomputes the features of every clip of `lib` for `config`.
    pub fn new(lib: &MotionLib, config: WindowConfig) -> anyhow::Result<Self> {
        let dim = config.window_dim();
        let sampler = WindowSampler::new(lib, config).map_err(anyhow::Error::msg)?;
        Ok(Self { sampler, dim, buf: Vec::new() })
    }
}

impl ExpertSource for MotionExpert {
    fn sample(&mut self, n: usize, rng: &mut ChaCha8Rng) -> Result<Matrix, EnvError> {
        self.buf.clear();
        self.sampler.sample(rng, n, &mut self.buf);
        Matrix::from_vec(n, self.dim, std::mem::take(&mut self.buf), "expert windows")
            .map_err(|e| EnvError::Other(e.to_string()))
    }
}
