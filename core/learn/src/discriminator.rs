//! The AMP discriminator over flattened `(t*+1)`-frame windows: objective (BCE or least
//! squares), style reward, gradient penalty on reference samples, weight-decay groups and an
//! optional replay buffer of policy windows.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::config::AmpConfig;
use crate::error::LearnError;
use crate::linalg::Matrix;
use crate::losses::{DiscObjective, disc_loss, says_reference, style_reward};
use crate::mlp::{Init, Mlp, MlpSpec};
use crate::penalty::gradient_penalty;

/// The discriminator network and its objective.
#[derive(Clone, Debug, PartialEq)]
pub struct Discriminator {
    /// MLP window → logit.
    pub net: Mlp,
    /// Objective (and thus style reward).
    pub objective: DiscObjective,
    /// Gradient-penalty weight.
    pub grad_penalty: f32,
}

/// Statistics of one discriminator loss evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscStats {
    /// Objective value (without the penalty).
    pub loss: f64,
    /// Penalty value `w_gp·mean‖∇D‖²`.
    pub penalty: f64,
    /// Mean logit on policy windows.
    pub logit_policy: f64,
    /// Mean logit on reference windows.
    pub logit_expert: f64,
    /// Share of policy and reference windows classified correctly.
    pub accuracy: f64,
}

impl Discriminator {
    /// A fresh discriminator for windows of width `input`.
    pub fn new(cfg: &AmpConfig, input: usize, rng: &mut ChaCha8Rng) -> Self {
        let spec = MlpSpec { input, hidden: cfg.hidden.clone(), output: 1, activation: cfg.activation };
        let later = cfg.later_layer_init;
        let net = Mlp::with_init(spec, rng, |i| match later {
            Some(s) if i > 0 => Init::Uniform(s),
            _ => Init::TorchDefault,
        });
        Self { net, objective: cfg.objective, grad_penalty: cfg.grad_penalty }
    }

    /// Logits of a batch of windows.
    pub fn logits(&self, windows: &Matrix) -> Result<Vec<f32>, LearnError> {
        Ok(self.net.predict(windows)?.data)
    }

    /// Style rewards of a batch of windows.
    pub fn style_rewards(&self, windows: &Matrix) -> Result<(Vec<f32>, Vec<f32>), LearnError> {
        let logits = self.logits(windows)?;
        let rewards = logits.iter().map(|l| style_reward(self.objective, *l)).collect();
        Ok((rewards, logits))
    }

    /// Objective on `expert` and `policy` windows plus the penalty on `expert`; adds the
    /// parameter gradient to `grad`.
    pub fn loss_and_grad(
        &self,
        expert: Matrix,
        policy: Matrix,
        grad: &mut [f32],
    ) -> Result<DiscStats, LearnError> {
        let ce = self.net.forward(expert)?;
        let cp = self.net.forward(policy)?;
        let (le, lp) = (&ce.output().data, &cp.output().data);
        let (loss, ge, gp) = disc_loss(self.objective, le, lp);
        let ge = Matrix { rows: le.len(), cols: 1, data: ge };
        let gp = Matrix { rows: lp.len(), cols: 1, data: gp };
        self.net.backward(&ce, &ge, grad, false)?;
        self.net.backward(&cp, &gp, grad, false)?;
        let penalty = if self.grad_penalty > 0.0 {
            gradient_penalty(&self.net, &ce, self.grad_penalty, grad)?
        } else {
            0.0
        };
        let mean = |v: &[f32]| v.iter().map(|x| *x as f64).sum::<f64>() / v.len().max(1) as f64;
        let correct = le.iter().filter(|l| says_reference(**l)).count()
            + lp.iter().filter(|l| !says_reference(**l)).count();
        Ok(DiscStats {
            loss,
            penalty: penalty as f64,
            logit_policy: mean(lp),
            logit_expert: mean(le),
            accuracy: correct as f64 / (le.len() + lp.len()).max(1) as f64,
        })
    }
}

/// A ring buffer of past policy windows; the discriminator's policy samples are drawn from it
/// when enabled (capacity > 0).
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayBuffer {
    /// Maximum windows kept.
    pub capacity: usize,
    /// Window width.
    pub dim: usize,
    /// Stored windows, row-major, `len × dim` used.
    pub data: Vec<f32>,
    /// Windows stored.
    pub len: usize,
    /// Next slot to overwrite.
    pub next: usize,
}

impl ReplayBuffer {
    /// An empty buffer.
    pub fn new(capacity: usize, dim: usize) -> Self {
        Self { capacity, dim, data: vec![0.0; capacity * dim], len: 0, next: 0 }
    }

    /// Appends windows, overwriting the oldest when full.
    pub fn push(&mut self, windows: &Matrix) {
        for i in 0..windows.rows {
            let slot = self.next;
            self.data[slot * self.dim..(slot + 1) * self.dim].copy_from_slice(windows.row(i));
            self.next = (self.next + 1) % self.capacity;
            self.len = (self.len + 1).min(self.capacity);
        }
    }

    /// Draws `n` stored windows uniformly with replacement.
    pub fn sample(&self, n: usize, rng: &mut ChaCha8Rng) -> Matrix {
        let mut out = Matrix::zeros(n, self.dim);
        if self.len == 0 {
            return out;
        }
        for k in 0..n {
            let i = rng.random_range(0..self.len);
            out.row_mut(k).copy_from_slice(&self.data[i * self.dim..(i + 1) * self.dim]);
        }
        out
    }
}
