//! Running mean / variance normalizer for observations (merged batch statistics in f64, the
//! parallel-variance formula of Chan et al.), frozen or updating.

use serde::{Deserialize, Serialize};

use crate::linalg::Matrix;

/// Per-feature running statistics and the normalization `(x − μ) / √(σ² + ε)`, clipped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    /// Running means.
    pub mean: Vec<f64>,
    /// Running (population) variances.
    pub var: Vec<f64>,
    /// Samples seen.
    pub count: f64,
    /// Normalized values are clipped to ±`clip`.
    pub clip: f32,
}

impl Normalizer {
    /// A normalizer for `dim` features (mean 0, variance 1, no samples yet).
    pub fn new(dim: usize, clip: f32) -> Self {
        Self { mean: vec![0.0; dim], var: vec![1.0; dim], count: 0.0, clip }
    }

    /// Merges the statistics of a batch.
    pub fn update(&mut self, batch: &Matrix) {
        if batch.rows == 0 {
            return;
        }
        let n = batch.rows as f64;
        for j in 0..batch.cols {
            let mut m = 0.0;
            for i in 0..batch.rows {
                m += batch.data[i * batch.cols + j] as f64;
            }
            m /= n;
            let mut v = 0.0;
            for i in 0..batch.rows {
                let d = batch.data[i * batch.cols + j] as f64 - m;
                v += d * d;
            }
            v /= n;
            let total = self.count + n;
            let delta = m - self.mean[j];
            self.mean[j] += delta * n / total;
            self.var[j] = (self.var[j] * self.count + v * n + delta * delta * self.count * n / total) / total;
        }
        self.count += n;
    }

    /// Normalizes a batch in place.
    pub fn apply(&self, batch: &mut Matrix) {
        let cols = batch.cols;
        for row in batch.data.chunks_exact_mut(cols) {
            for (j, x) in row.iter_mut().enumerate() {
                let y = ((*x as f64 - self.mean[j]) / (self.var[j] + 1e-8).sqrt()) as f32;
                *x = y.clamp(-self.clip, self.clip);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two merged batches give the same statistics as the concatenated data.
    #[test]
    fn merged_statistics_equal_whole_data_statistics() {
        let a = Matrix { rows: 3, cols: 2, data: vec![1.0, 10.0, 2.0, 20.0, 4.0, 40.0] };
        let b = Matrix { rows: 2, cols: 2, data: vec![-1.0, 0.0, 7.0, 5.0] };
        let mut nrm = Normalizer::new(2, 5.0);
        nrm.update(&a);
        nrm.update(&b);
        let col0 = [1.0f64, 2.0, 4.0, -1.0, 7.0];
        let mean0 = col0.iter().sum::<f64>() / 5.0;
        let var0 = col0.iter().map(|x| (x - mean0).powi(2)).sum::<f64>() / 5.0;
        assert!((nrm.mean[0] - mean0).abs() < 1e-12);
        assert!((nrm.var[0] - var0).abs() < 1e-12);
        let mut x = Matrix { rows: 1, cols: 2, data: vec![mean0 as f32, 1e9] };
        nrm.apply(&mut x);
        assert!(x.data[0].abs() < 1e-6);
        assert_eq!(x.data[1], 5.0);
    }
}
