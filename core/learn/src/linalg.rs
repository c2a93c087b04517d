//! Row-major f32 matrices and the three matrix products the networks need, on faer.
//!
//! Every batch in this crate is a row-major [`Matrix`]: one sample per row, like a PyTorch
//! tensor of shape `[N, D]`. Weights are row-major `out × in`, like `torch.nn.Linear`.
//!
//! Determinism for any thread count: a product is split into blocks of rows of a *fixed*
//! size (independent of the number of threads), each block is computed by faer with
//! `Par::Seq`, and the blocks run in parallel on the current rayon pool. No reduction is ever
//! split across threads, so every output element is computed by the same sequence of
//! operations whether one or many threads run.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::LearnError;

/// Rows per parallel block when the output rows are samples.
const SAMPLE_BLOCK: usize = 256;
/// Rows per parallel block when the output rows are neurons (weight gradients).
const NEURON_BLOCK: usize = 64;

/// A dense row-major f32 matrix: `rows` samples of `cols` values each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Matrix {
    /// Number of rows (samples).
    pub rows: usize,
    /// Number of columns (features).
    pub cols: usize,
    /// `rows * cols` values, row after row.
    pub data: Vec<f32>,
}

impl Matrix {
    /// A `rows × cols` matrix of zeros.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self { rows, cols, data: vec![0.0; rows * cols] }
    }

    /// Wraps row-major data, checking that its length is `rows * cols`; `what` names the
    /// quantity in the error message.
    pub fn from_vec(rows: usize, cols: usize, data: Vec<f32>, what: &str) -> Result<Self, LearnError> {
        if data.len() != rows * cols {
            return Err(LearnError::Shape {
                what: what.to_string(),
                expected: format!("{rows} × {cols} = {} values", rows * cols),
                got: format!("{} values", data.len()),
            });
        }
        Ok(Self { rows, cols, data })
    }

    /// Row `i` as a slice.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// Row `i` as a mutable slice.
    pub fn row_mut(&mut self, i: usize) -> &mut [f32] {
        &mut self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// Checks the column count, naming `what` in the error.
    pub fn expect_cols(&self, cols: usize, what: &str) -> Result<(), LearnError> {
        if self.cols != cols || self.data.len() != self.rows * self.cols {
            return Err(LearnError::Shape {
                what: what.to_string(),
                expected: format!("{cols} columns"),
                got: format!("{} × {} ({} values)", self.rows, self.cols, self.data.len()),
            });
        }
        Ok(())
    }

    /// The rows whose indices are listed, in that order.
    pub fn gather_rows(&self, indices: &[usize]) -> Matrix {
        let mut out = Matrix::zeros(indices.len(), self.cols);
        for (k, &i) in indices.iter().enumerate() {
            out.row_mut(k).copy_from_slice(self.row(i));
        }
        out
    }

    /// `true` when every value is finite.
    pub fn all_finite(&self) -> bool {
        self.data.iter().all(|v| v.is_finite())
    }
}

/// How a product combines with what is already in the destination.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Mode {
    /// `dst = a · b`.
    Replace,
    /// `dst += a · b`.
    Add,
}

fn accum(mode: Mode) -> Accum {
    match mode {
        Mode::Replace => Accum::Replace,
        Mode::Add => Accum::Add,
    }
}

/// `dst[N×out] (=|+=) x[N×in] · wᵀ` with `w` row-major `out × in` (a linear layer's forward).
pub(crate) fn x_wt(dst: &mut [f32], x: &[f32], w: &[f32], n: usize, inp: usize, out: usize, mode: Mode) {
    let wt = MatRef::from_row_major_slice(w, out, inp).transpose();
    by_row_blocks(dst, out, n, SAMPLE_BLOCK, |r0, rows, block| {
        let xb = MatRef::from_row_major_slice(&x[r0 * inp..(r0 + rows) * inp], rows, inp);
        let d = MatMut::from_row_major_slice_mut(block, rows, out);
        matmul(d, accum(mode), xb, wt, 1.0f32, Par::Seq);
    });
}

/// `dst[N×in] (=|+=) g[N×out] · w` with `w` row-major `out × in` (gradient to a layer's input).
pub(crate) fn g_w(dst: &mut [f32], g: &[f32], w: &[f32], n: usize, inp: usize, out: usize, mode: Mode) {
    let wm = MatRef::from_row_major_slice(w, out, inp);
    by_row_blocks(dst, inp, n, SAMPLE_BLOCK, |r0, rows, block| {
        let gb = MatRef::from_row_major_slice(&g[r0 * out..(r0 + rows) * out], rows, out);
        let d = MatMut::from_row_major_slice_mut(block, rows, inp);
        matmul(d, accum(mode), gb, wm, 1.0f32, Par::Seq);
    });
}

/// `dst[out×in] (=|+=) g[N×out]ᵀ · x[N×in]` (a linear layer's weight gradient).
pub(crate) fn gt_x(dst: &mut [f32], g: &[f32], x: &[f32], n: usize, inp: usize, out: usize, mode: Mode) {
    let gt = MatRef::from_row_major_slice(g, n, out).transpose();
    let xm = MatRef::from_row_major_slice(x, n, inp);
    by_row_blocks(dst, inp, out, NEURON_BLOCK, |r0, rows, block| {
        let d = MatMut::from_row_major_slice_mut(block, rows, inp);
        matmul(d, accum(mode), gt.subrows(r0, rows), xm, 1.0f32, Par::Seq);
    });
}

/// Splits a row-major `rows × cols` destination into fixed blocks of `block` rows and calls
/// `f(first_row, row_count, block_slice)` for each, in parallel on the current rayon pool.
fn by_row_blocks<F>(dst: &mut [f32], cols: usize, rows: usize, block: usize, f: F)
where
    F: Fn(usize, usize, &mut [f32]) + Sync,
{
    debug_assert_eq!(dst.len(), rows * cols);
    if rows == 0 || cols == 0 {
        return;
    }
    if rows <= block {
        // One block: run inline, without a round trip through the pool (batch-1 latency).
        f(0, rows, dst);
        return;
    }
    dst.par_chunks_mut(block * cols).enumerate().for_each(|(b, chunk)| {
        let r0 = b * block;
        f(r0, chunk.len() / cols, chunk);
    });
}

/// Sums the rows of a row-major `n × cols` matrix into `dst` (`dst += Σ rows`), sequentially
/// in row order, so the result never depends on the thread count.
pub(crate) fn add_column_sums(dst: &mut [f32], g: &[f32], cols: usize) {
    for row in g.chunks_exact(cols) {
        for (d, v) in dst.iter_mut().zip(row) {
            *d += v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &[f32], b: &[f32], m: usize, k: usize, n: usize) -> Vec<f32> {
        let mut out = vec![0.0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                let mut s = 0.0f64;
                for l in 0..k {
                    s += a[i * k + l] as f64 * b[l * n + j] as f64;
                }
                out[i * n + j] = s as f32;
            }
        }
        out
    }

    fn transpose(a: &[f32], r: usize, c: usize) -> Vec<f32> {
        let mut t = vec![0.0; r * c];
        for i in 0..r {
            for j in 0..c {
                t[j * r + i] = a[i * c + j];
            }
        }
        t
    }

    fn data(len: usize, salt: u32) -> Vec<f32> {
        (0..len).map(|i| (((i as u32).wrapping_mul(2654435761) ^ salt) % 1000) as f32 / 500.0 - 1.0).collect()
    }

    #[test]
    fn products_match_naive_reference_across_block_edges() {
        let (n, inp, out) = (300, 7, 70); // 300 > one sample block, 70 > one neuron block
        let x = data(n * inp, 1);
        let w = data(out * inp, 2);
        let g = data(n * out, 3);
        let mut z = vec![0.0; n * out];
        x_wt(&mut z, &x, &w, n, inp, out, Mode::Replace);
        let want = naive(&x, &transpose(&w, out, inp), n, inp, out);
        assert!(z.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-4));
        let mut dx = vec![1.0; n * inp];
        g_w(&mut dx, &g, &w, n, inp, out, Mode::Add);
        let want = naive(&g, &w, n, out, inp);
        assert!(dx.iter().zip(&want).all(|(a, b)| (a - 1.0 - b).abs() < 1e-4));
        let mut dw = vec![0.0; out * inp];
        gt_x(&mut dw, &g, &x, n, inp, out, Mode::Replace);
        let want = naive(&transpose(&g, n, out), &x, out, n, inp);
        assert!(dw.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-3));
    }

    #[test]
    fn from_vec_rejects_wrong_length() {
        let err = Matrix::from_vec(2, 3, vec![0.0; 5], "actor obs").unwrap_err();
        assert!(err.to_string().contains("actor obs"));
    }
}
