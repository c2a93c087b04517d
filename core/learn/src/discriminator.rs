//! The AMP discriminator over flattened `(t*+1)`-frame windows: objective (BCE or least
//! squares), style reward, gradient penalty on reference samples, weight-decay groups and an
//! optional replay buffer of policy windows.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::adam::Adam;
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
    /// Weight of the logit regularization `‖w_out‖²` on the output layer's weights.
    pub logit_reg: f32,
}

/// Statistics of one discriminator loss evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscStats {
    /// Objective value plus the logit regularization (without the gradient penalty).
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

impl DiscStats {
    /// Adds `other` field by field (for means over steps).
    pub fn add(&mut self, other: &DiscStats) {
        self.loss += other.loss;
        self.penalty += other.penalty;
        self.logit_policy += other.logit_policy;
        self.logit_expert += other.logit_expert;
        self.accuracy += other.accuracy;
    }

    /// Every field multiplied by `k`.
    pub fn scaled(&self, k: f64) -> DiscStats {
        DiscStats {
            loss: self.loss * k,
            penalty: self.penalty * k,
            logit_policy: self.logit_policy * k,
            logit_expert: self.logit_expert * k,
            accuracy: self.accuracy * k,
        }
    }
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
        Self { net, objective: cfg.objective, grad_penalty: cfg.grad_penalty, logit_reg: cfg.logit_reg }
    }

    /// The style reward an undecided discriminator (logit 0) gives: what a window that does not
    /// show the policy's own behaviour earns ([`crate::env::StepOut::amp_valid`]).
    pub fn neutral_style_reward(&self) -> f32 {
        style_reward(self.objective, 0.0)
    }

    /// Style rewards of a batch of windows, the neutral reward where `valid` is `false`.
    pub fn style_rewards_masked(
        &self,
        windows: &Matrix,
        valid: &[bool],
    ) -> Result<(Vec<f32>, Vec<f32>), LearnError> {
        let (mut rewards, logits) = self.style_rewards(windows)?;
        let neutral = self.neutral_style_reward();
        for (r, ok) in rewards.iter_mut().zip(valid) {
            if !ok {
                *r = neutral;
            }
        }
        Ok((rewards, logits))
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
        let mut logit_reg = 0.0f64;
        if self.logit_reg > 0.0 {
            let (_, _, _, w, _) = self.net.layer(self.net.num_layers() - 1);
            for k in w {
                let p = self.net.params()[k];
                logit_reg += (self.logit_reg * p * p) as f64;
                grad[k] += 2.0 * self.logit_reg * p;
            }
        }
        let mean = |v: &[f32]| v.iter().map(|x| *x as f64).sum::<f64>() / v.len().max(1) as f64;
        let correct = le.iter().filter(|l| says_reference(**l)).count()
            + lp.iter().filter(|l| !says_reference(**l)).count();
        Ok(DiscStats {
            loss: loss + logit_reg,
            penalty: penalty as f64,
            logit_policy: mean(lp),
            logit_expert: mean(le),
            accuracy: correct as f64 / (le.len() + lp.len()).max(1) as f64,
        })
    }
}

impl Discriminator {
    /// One Adam step of the trunk and head parameter groups with gradient `grad`.
    pub fn apply_step(&mut self, trunk: &mut Adam, head: &mut Adam, grad: &[f32], lr: f32) {
        let range = self.net.head_range();
        let (trunk_p, head_p) = self.net.params_mut().split_at_mut(range.start);
        let (trunk_g, head_g) = grad.split_at(range.start);
        trunk.step(trunk_p, trunk_g, lr);
        head.step(head_p, head_g, lr);
    }

    /// One training step on its own: loss, penalty and logit regularization on `expert`
    /// against `policy`, then the Adam step. `None` (and no step) when a value was not finite.
    pub fn train_step(
        &mut self,
        trunk: &mut Adam,
        head: &mut Adam,
        expert: Matrix,
        policy: Matrix,
        lr: f32,
    ) -> Result<Option<DiscStats>, LearnError> {
        let mut g = vec![0.0f32; self.net.num_params()];
        let st = self.loss_and_grad(expert, policy, &mut g)?;
        if !(st.loss.is_finite() && st.penalty.is_finite()) || g.iter().any(|v| !v.is_finite()) {
            tracing::warn!("non-finite discriminator loss or gradient: step skipped");
            return Ok(None);
        }
        self.apply_step(trunk, head, &g, lr);
        Ok(Some(st))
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

    /// Appends the windows marked valid (all of them when `valid` is empty), overwriting the
    /// oldest when full.
    pub fn push(&mut self, windows: &Matrix, valid: &[bool]) {
        for i in 0..windows.rows {
            if valid.get(i) == Some(&false) {
                continue;
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{LearnConfig, Profile};
    use rand::SeedableRng;

    fn initial_logits(cfg: &AmpConfig) -> f64 {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let disc = Discriminator::new(cfg, 570, &mut rng);
        let x = Matrix {
            rows: 256,
            cols: 570,
            data: (0..256 * 570).map(|_| rng.random_range(-1.0f32..1.0)).collect(),
        };
        let l = disc.logits(&x).unwrap();
        l.iter().map(|v| v.abs() as f64).sum::<f64>() / l.len() as f64
    }

    /// Issue 7, F6: the paper profile's discriminator starts undecided (|logit| of order 0.1),
    /// while the release's U(−1, 1) later layers on the paper's deeper net give logits of
    /// order 10² — a style reward of several units per step at iteration 0.
    #[test]
    fn the_paper_discriminator_starts_near_chance() {
        let paper = LearnConfig::for_profile(Profile::Paper).amp;
        let near = initial_logits(&paper);
        let big = initial_logits(&AmpConfig { later_layer_init: Some(1.0), ..paper.clone() });
        println!("mean |logit| at init: paper {near:.3}, release init on the paper net {big:.1}");
        assert!(near < 0.5, "paper init: mean |logit| {near}");
        assert!(big > 20.0, "the release init on the deeper net should be far from chance: {big}");
        let style = style_reward(paper.objective, near as f32);
        assert!(style < 1.0, "{style}");
    }

    #[test]
    fn masked_windows_earn_the_neutral_reward() {
        let cfg = AmpConfig { hidden: vec![8], later_layer_init: Some(1.0), ..LearnConfig::default().amp };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let disc = Discriminator::new(&cfg, 4, &mut rng);
        let x = Matrix { rows: 2, cols: 4, data: vec![3.0, -2.0, 1.0, 0.5, 3.0, -2.0, 1.0, 0.5] };
        let (r, _) = disc.style_rewards_masked(&x, &[true, false]).unwrap();
        assert_eq!(r[1], style_reward(cfg.objective, 0.0));
        assert_ne!(r[0], r[1], "the unmasked window is scored by the network");
    }
}
