//! The twin critics Q(s, a) of the off-policy learner and their target copies, with a scalar
//! (TD3) or categorical (C51) value head.
//!
//! Scalar: loss `mean (Q(s,a) − y)²` per critic. Categorical: each critic outputs logits over
//! `atoms` fixed return values z_j; Q = Σ_j softmax(l)_j z_j; the target distribution is the
//! next-state distribution shifted by the n-step return and discount, projected back onto the
//! support (Bellemare et al. 2017), and the loss is its cross-entropy with the prediction.
//! The clipped double-Q target takes, per sample, the target critic with the smaller value.

use crate::error::LearnError;
use crate::linalg::Matrix;
use crate::mlp::Mlp;

use super::config::{CriticHead, TwinTarget};

/// Value-head arithmetic for one head kind.
#[derive(Clone, Debug, PartialEq)]
pub struct ValueHead {
    /// The atoms of the categorical head (empty for a scalar head).
    pub support: Vec<f32>,
}

impl ValueHead {
    /// The head for a config.
    pub fn new(head: &CriticHead) -> Self {
        match *head {
            CriticHead::Scalar => Self { support: Vec::new() },
            CriticHead::Distributional { atoms, v_min, v_max } => {
                let dz = (v_max - v_min) / (atoms - 1) as f32;
                Self { support: (0..atoms).map(|j| v_min + dz * j as f32).collect() }
            }
        }
    }

    /// Network outputs per critic: 1 for a scalar head, the number of atoms otherwise.
    pub fn outputs(&self) -> usize {
        self.support.len().max(1)
    }

    fn categorical(&self) -> bool {
        !self.support.is_empty()
    }

    /// Expected value of each row of critic outputs.
    pub fn values(&self, out: &Matrix) -> Vec<f32> {
        if !self.categorical() {
            return out.data.clone();
        }
        (0..out.rows)
            .map(|i| {
                let p = softmax(out.row(i));
                p.iter().zip(&self.support).map(|(p, z)| p * z).sum()
            })
            .collect()
    }

    /// ∂(mean of −Q)/∂outputs for a batch: the gradient the actor loss `−mean Q(s, π(s))`
    /// sends into the critic's outputs (scaled by `scale`).
    pub fn neg_value_grad(&self, out: &Matrix, scale: f32) -> Matrix {
        let n = out.rows.max(1) as f32;
        if !self.categorical() {
            return Matrix { rows: out.rows, cols: 1, data: vec![-scale / n; out.rows] };
        }
        let mut g = Matrix::zeros(out.rows, out.cols);
        for i in 0..out.rows {
            let p = softmax(out.row(i));
            let q: f32 = p.iter().zip(&self.support).map(|(p, z)| p * z).sum();
            for (j, gj) in g.row_mut(i).iter_mut().enumerate() {
                *gj = -scale / n * p[j] * (self.support[j] - q);
            }
        }
        g
    }

    /// The regression target of each sample: for a scalar head `G + d·v` with `v` the chosen
    /// target value; for a categorical head the projected distribution of the chosen target
    /// critic. `targets` are the two target critics' outputs on the next state.
    pub fn target(
        &self,
        targets: [&Matrix; 2],
        returns: &[f32],
        discounts: &[f32],
        twin: TwinTarget,
    ) -> Matrix {
        let v = [self.values(targets[0]), self.values(targets[1])];
        let n = returns.len();
        if !self.categorical() {
            let data = (0..n)
                .map(|i| {
                    let next = match twin {
                        TwinTarget::Min => v[0][i].min(v[1][i]),
                        TwinTarget::Mean => 0.5 * (v[0][i] + v[1][i]),
                    };
                    returns[i] + discounts[i] * next
                })
                .collect();
            return Matrix { rows: n, cols: 1, data };
        }
        let atoms = self.support.len();
        let mut out = Matrix::zeros(n, atoms);
        for i in 0..n {
            let probs = match twin {
                TwinTarget::Min => {
                    let pick = if v[0][i] <= v[1][i] { 0 } else { 1 };
                    softmax(targets[pick].row(i))
                }
                TwinTarget::Mean => {
                    let (a, b) = (softmax(targets[0].row(i)), softmax(targets[1].row(i)));
                    a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).collect()
                }
            };
            self.project(&probs, returns[i], discounts[i], out.row_mut(i));
        }
        out
    }

    /// C51 projection of the distribution `probs` on the support, shifted to `g + d·z`, onto
    /// the support (mass beyond either end goes to that end).
    fn project(&self, probs: &[f32], g: f32, d: f32, out: &mut [f32]) {
        let z = &self.support;
        let (v_min, v_max) = (z[0], z[z.len() - 1]);
        let dz = z[1] - z[0];
        out.iter_mut().for_each(|o| *o = 0.0);
        for (p, zj) in probs.iter().zip(z) {
            let tz = (g + d * zj).clamp(v_min, v_max);
            let b = (tz - v_min) / dz;
            let (l, u) = (b.floor() as usize, b.ceil() as usize);
            let l = l.min(z.len() - 1);
            let u = u.min(z.len() - 1);
            if l == u {
                out[l] += p;
            } else {
                out[l] += p * (u as f32 - b);
                out[u] += p * (b - l as f32);
            }
        }
    }

    /// Loss of critic outputs against targets and its gradient with respect to the outputs
    /// (mean over the batch).
    pub fn loss(&self, out: &Matrix, target: &Matrix) -> (f64, Matrix) {
        let n = out.rows.max(1);
        let mut g = Matrix::zeros(out.rows, out.cols);
        let mut loss = 0.0f64;
        if !self.categorical() {
            for i in 0..out.rows {
                let e = out.data[i] - target.data[i];
                loss += (e * e) as f64;
                g.data[i] = 2.0 * e / n as f32;
            }
            return (loss / n as f64, g);
        }
        for i in 0..out.rows {
            let p = softmax(out.row(i));
            let m = target.row(i);
            for j in 0..out.cols {
                loss -= (m[j] * p[j].max(1e-12).ln()) as f64;
                g.row_mut(i)[j] = (p[j] - m[j]) / n as f32;
            }
        }
        (loss / n as f64, g)
    }
}

/// Numerically stable softmax of one row.
pub fn softmax(l: &[f32]) -> Vec<f32> {
    let m = l.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let e: Vec<f32> = l.iter().map(|x| (x - m).exp()).collect();
    let s: f32 = e.iter().sum();
    e.into_iter().map(|x| x / s).collect()
}

/// Two online critics and their target copies.
#[derive(Clone, Debug, PartialEq)]
pub struct TwinCritic {
    /// Online critics.
    pub online: [Mlp; 2],
    /// Target critics (Polyak averages of the online ones).
    pub target: [Mlp; 2],
}

impl TwinCritic {
    /// Twin critics from two fresh networks; the targets start as copies.
    pub fn new(a: Mlp, b: Mlp) -> Self {
        Self { target: [a.clone(), b.clone()], online: [a, b] }
    }

    /// `θ' ← (1 − τ)θ' + τθ` for both targets.
    pub fn polyak(&mut self, tau: f32) {
        for (t, o) in self.target.iter_mut().zip(&self.online) {
            polyak(t, o, tau);
        }
    }
}

/// `target ← (1 − τ)·target + τ·online`, parameter by parameter.
pub fn polyak(target: &mut Mlp, online: &Mlp, tau: f32) {
    for (t, o) in target.params_mut().iter_mut().zip(online.params()) {
        *t += tau * (o - *t);
    }
}

/// Rows `[a | b]`: each row of `a` followed by the same row of `b`.
pub fn concat_cols(a: &Matrix, b: &Matrix) -> Result<Matrix, LearnError> {
    if a.rows != b.rows {
        return Err(LearnError::Shape {
            what: "critic input (observation ⊕ action)".into(),
            expected: format!("{} rows", a.rows),
            got: format!("{}", b.rows),
        });
    }
    let cols = a.cols + b.cols;
    let mut data = Vec::with_capacity(a.rows * cols);
    for i in 0..a.rows {
        data.extend_from_slice(a.row(i));
        data.extend_from_slice(b.row(i));
    }
    Ok(Matrix { rows: a.rows, cols, data })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn head() -> ValueHead {
        ValueHead::new(&CriticHead::Distributional { atoms: 5, v_min: 0.0, v_max: 4.0 })
    }

    #[test]
    fn projection_of_a_point_mass_matches_hand_values() {
        let h = head();
        let mut out = [0.0; 5];
        // All mass on z = 2, shifted to 0.5 + 0.5·2 = 1.5: split evenly between 1 and 2.
        h.project(&[0.0, 0.0, 1.0, 0.0, 0.0], 0.5, 0.5, &mut out);
        assert_eq!(out, [0.0, 0.5, 0.5, 0.0, 0.0]);
        // Beyond the support: clamped to v_max.
        h.project(&[0.0, 0.0, 0.0, 0.0, 1.0], 3.0, 0.9, &mut out);
        assert_eq!(out, [0.0, 0.0, 0.0, 0.0, 1.0]);
        // Terminal (d = 0): everything at the return 2.25 → 0.75 on 2, 0.25 on 3.
        h.project(&[0.2, 0.2, 0.2, 0.2, 0.2], 2.25, 0.0, &mut out);
        assert!((out[2] - 0.75).abs() < 1e-6 && (out[3] - 0.25).abs() < 1e-6, "{out:?}");
        assert!((out.iter().sum::<f32>() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn clipped_double_q_takes_the_smaller_target() {
        let h = ValueHead::new(&CriticHead::Scalar);
        let a = Matrix { rows: 2, cols: 1, data: vec![1.0, 5.0] };
        let b = Matrix { rows: 2, cols: 1, data: vec![2.0, 3.0] };
        let t = h.target([&a, &b], &[0.5, 0.5], &[0.9, 0.0], TwinTarget::Min);
        assert_eq!(t.data, vec![0.5 + 0.9, 0.5]);
        let t = h.target([&a, &b], &[0.0, 0.0], &[1.0, 1.0], TwinTarget::Mean);
        assert_eq!(t.data, vec![1.5, 4.0]);
    }

    /// The analytic gradients of the C51 loss and of −Q agree with central differences.
    #[test]
    fn categorical_gradients_match_finite_differences() {
        let h = head();
        let out =
            Matrix { rows: 2, cols: 5, data: vec![0.1, -0.3, 0.7, 0.2, -1.0, 1.5, 0.0, -0.5, 0.3, 0.9] };
        let target =
            Matrix { rows: 2, cols: 5, data: vec![0.0, 0.5, 0.5, 0.0, 0.0, 0.1, 0.2, 0.3, 0.2, 0.2] };
        let (_, g) = h.loss(&out, &target);
        let gq = h.neg_value_grad(&out, 1.0);
        let eps = 1e-3f32;
        for k in 0..out.data.len() {
            let mut p = out.clone();
            let mut m = out.clone();
            p.data[k] += eps;
            m.data[k] -= eps;
            let num = (h.loss(&p, &target).0 - h.loss(&m, &target).0) / (2.0 * eps as f64);
            assert!((num - g.data[k] as f64).abs() < 1e-3, "loss grad {k}: {num} vs {}", g.data[k]);
            let negq = |o: &Matrix| -(h.values(o).iter().sum::<f32>() as f64) / o.rows as f64;
            let num = (negq(&p) - negq(&m)) / (2.0 * eps as f64);
            assert!((num - gq.data[k] as f64).abs() < 1e-3, "−Q grad {k}: {num} vs {}", gq.data[k]);
        }
    }
}
