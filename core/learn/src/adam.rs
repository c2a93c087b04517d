//! Adam with bias correction and optional L2 weight decay (PyTorch `Adam(weight_decay=…)`, not
//! AdamW), and global gradient-norm clipping.

use serde::{Deserialize, Serialize};

/// Adam state for one parameter group (one flat parameter slice).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    /// First-moment estimates.
    pub m: Vec<f32>,
    /// Second-moment estimates.
    pub v: Vec<f32>,
    /// Steps taken so far (for bias correction).
    pub step: u64,
    /// β1.
    pub beta1: f32,
    /// β2.
    pub beta2: f32,
    /// ε (1e-8 in the paper and the release).
    pub eps: f32,
    /// L2 weight decay added to the gradient (`g + wd·θ`), 0 for none.
    pub weight_decay: f32,
}

impl Adam {
    /// Fresh state for `len` parameters with β = (0.9, 0.999), ε = 1e-8.
    pub fn new(len: usize, weight_decay: f32) -> Self {
        Self {
            m: vec![0.0; len],
            v: vec![0.0; len],
            step: 0,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay,
        }
    }

    /// One update of `params` with gradient `grad` at learning rate `lr`.
    pub fn step(&mut self, params: &mut [f32], grad: &[f32], lr: f32) {
        debug_assert_eq!(params.len(), grad.len());
        debug_assert_eq!(params.len(), self.m.len());
        self.step += 1;
        let t = self.step as i32;
        let bc1 = 1.0 - self.beta1.powi(t);
        let bc2 = 1.0 - self.beta2.powi(t);
        let (b1, b2, eps, wd) = (self.beta1, self.beta2, self.eps, self.weight_decay);
        let step_size = lr / bc1;
        let bc2_sqrt = bc2.sqrt();
        for (((p, g), m), v) in params.iter_mut().zip(grad).zip(&mut self.m).zip(&mut self.v) {
            let g = g + wd * *p;
            *m = b1 * *m + (1.0 - b1) * g;
            *v = b2 * *v + (1.0 - b2) * g * g;
            *p -= step_size * *m / (v.sqrt() / bc2_sqrt + eps);
        }
    }
}

/// Scales the gradients so that their joint L2 norm is at most `max_norm` (PyTorch
/// `clip_grad_norm_`, with its 1e-6 guard); returns the norm before clipping. The sum runs in
/// f64 in a fixed order.
pub fn clip_grad_norm(grads: &mut [&mut [f32]], max_norm: f32) -> f32 {
    let total: f64 = grads.iter().flat_map(|g| g.iter()).map(|v| (*v as f64) * (*v as f64)).sum();
    let norm = total.sqrt() as f32;
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        for g in grads.iter_mut() {
            g.iter_mut().for_each(|v| *v *= coef);
        }
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;

    /// First Adam step moves every parameter by −lr·sign(g) (bias-corrected m/√v = ±1).
    #[test]
    fn first_step_is_lr_times_sign() {
        let mut adam = Adam::new(3, 0.0);
        let mut p = vec![1.0, -2.0, 0.5];
        adam.step(&mut p, &[0.3, -4.0, 1e-3], 0.01);
        let want = [0.99, -1.99, 0.49];
        for (a, b) in p.iter().zip(want) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }

    /// Hand-computed second step with weight decay 0.1 on one parameter.
    #[test]
    fn second_step_with_weight_decay_matches_hand_computation() {
        let mut adam = Adam::new(1, 0.1);
        let mut p = vec![2.0f32];
        adam.step(&mut p, &[1.0], 0.1);
        adam.step(&mut p, &[0.5], 0.1);
        // Reference in f64: g1 = 1.2, p1 = 1.9; g2 = 0.5 + 0.19 = 0.69.
        let (b1, b2) = (0.9f64, 0.999f64);
        let (g1, p1) = (1.2f64, 1.9f64);
        let g2 = 0.5 + 0.1 * p1;
        let m = b1 * (1.0 - b1) * g1 + (1.0 - b1) * g2;
        let v = b2 * (1.0 - b2) * g1 * g1 + (1.0 - b2) * g2 * g2;
        let p2 = p1 - 0.1 * (m / (1.0 - b1 * b1)) / ((v / (1.0 - b2 * b2)).sqrt() + 1e-8);
        assert!((p[0] as f64 - p2).abs() < 1e-5, "{} vs {p2}", p[0]);
    }

    #[test]
    fn clipping_scales_to_max_norm_and_leaves_small_gradients() {
        let mut a = vec![3.0f32, 0.0];
        let mut b = vec![4.0f32];
        let norm = clip_grad_norm(&mut [&mut a, &mut b], 1.0);
        assert!((norm - 5.0).abs() < 1e-6);
        let after = (a[0] * a[0] + b[0] * b[0]).sqrt();
        assert!((after - 1.0).abs() < 1e-5);
        let mut c = vec![0.3f32];
        clip_grad_norm(&mut [&mut c], 1.0);
        assert_eq!(c[0], 0.3);
    }
}
