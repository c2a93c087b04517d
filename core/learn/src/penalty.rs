//! The AMP gradient penalty `P = c·(1/N)·Σₙ ‖∂D/∂x(xₙ)‖²` of a scalar-output MLP and its exact
//! parameter gradient (double backward), derived by hand (`rust_stack.md` §1.4, generalised to
//! any depth) and proved by finite differences in `gradcheck`.
//!
//! First backward (seed 1 on D): `δ_{L−1} = 1`, `s_i = δ_{i+1} W_{i+1}`, `δ_i = s_i ⊙ φ'(z_i)`,
//! `g = δ_0 W_0`. Reverse pass with `ḡ = 2c·g/N`: `W̄_0 += δ_0ᵀ ḡ`, `δ̄_0 = ḡ W_0ᵀ`; per hidden
//! layer `s̄_i = δ̄_i ⊙ φ'(z_i)`, `z̄_i = δ̄_i ⊙ s_i ⊙ φ''(z_i)`, `W̄_{i+1} += δ_{i+1}ᵀ s̄_i`,
//! `δ̄_{i+1} = s̄_i W_{i+1}ᵀ`; finally the `z̄_i` are back-propagated through the forward pass
//! to every weight and bias. For ReLU φ'' = 0 and that last pass vanishes.

use crate::error::LearnError;
use crate::linalg::{Matrix, Mode, add_column_sums, g_w, gt_x, x_wt};
use crate::mlp::{Mlp, MlpCache, pointwise_with, pointwise_with2};

/// Computes the penalty `coef·mean‖∂D/∂x‖²` over the batch of `cache` (a forward pass of
/// `mlp`, whose output must be 1-wide) and adds its parameter gradient to `grad`.
pub fn gradient_penalty(mlp: &Mlp, cache: &MlpCache, coef: f32, grad: &mut [f32]) -> Result<f32, LearnError> {
    let spec = mlp.spec();
    if spec.output != 1 || grad.len() != mlp.num_params() {
        return Err(LearnError::Shape {
            what: "gradient penalty".into(),
            expected: format!("a 1-output network and {} gradient entries", mlp.num_params()),
            got: format!("{} outputs and {} gradient entries", spec.output, grad.len()),
        });
    }
    let n = cache.input.rows;
    if n == 0 {
        return Ok(0.0);
    }
    let act = spec.activation;
    let nl = mlp.num_layers();
    // First backward: δ_i (N × h_i) for every layer, s_i for every hidden layer.
    let mut delta: Vec<Matrix> = vec![Matrix::default(); nl];
    let mut s: Vec<Matrix> = vec![Matrix::default(); nl - 1];
    delta[nl - 1] = Matrix { rows: n, cols: 1, data: vec![1.0; n] };
    for i in (0..nl - 1).rev() {
        let (w, inp, out, _, _) = mlp.layer(i + 1);
        let mut si = Matrix::zeros(n, inp);
        g_w(&mut si.data, &delta[i + 1].data, w, n, inp, out, Mode::Replace);
        let mut di = si.clone();
        pointwise_with2(&mut di.data, &cache.pre[i].data, &cache.post[i].data, |v, z, a| {
            v * act.first_from_output(z, a)
        });
        s[i] = si;
        delta[i] = di;
    }
    let (w0, inp0, out0, w0r, _) = mlp.layer(0);
    let mut g = Matrix::zeros(n, inp0);
    g_w(&mut g.data, &delta[0].data, w0, n, inp0, out0, Mode::Replace);
    let value = coef * g.data.iter().map(|v| (*v as f64) * (*v as f64)).sum::<f64>() as f32 / n as f32;
    // Reverse pass.
    let scale = 2.0 * coef / n as f32;
    g.data.iter_mut().for_each(|v| *v *= scale);
    let gbar = g;
    gt_x(&mut grad[w0r], &delta[0].data, &gbar.data, n, inp0, out0, Mode::Add);
    let mut dbar = Matrix::zeros(n, out0);
    x_wt(&mut dbar.data, &gbar.data, w0, n, inp0, out0, Mode::Replace);
    let curved = !act.is_piecewise_linear();
    let mut zbar: Vec<Matrix> = Vec::with_capacity(nl - 1);
    for i in 0..nl - 1 {
        if curved {
            let mut zb = dbar.clone();
            pointwise_with(&mut zb.data, &s[i].data, |d, sv| d * sv);
            pointwise_with(&mut zb.data, &cache.pre[i].data, |v, z| v * act.second(z));
            zbar.push(zb);
        }
        let mut sbar = dbar;
        pointwise_with2(&mut sbar.data, &cache.pre[i].data, &cache.post[i].data, |v, z, a| {
            v * act.first_from_output(z, a)
        });
        let (w, inp, out, wr, _) = mlp.layer(i + 1);
        gt_x(&mut grad[wr], &delta[i + 1].data, &sbar.data, n, inp, out, Mode::Add);
        dbar = Matrix::zeros(n, out);
        if i + 2 < nl {
            x_wt(&mut dbar.data, &sbar.data, w, n, inp, out, Mode::Replace);
        }
    }
    if curved {
        let mut carry: Option<Matrix> = None;
        for i in (0..nl - 1).rev() {
            let mut total = zbar[i].clone();
            if let Some(c) = carry.take() {
                total.data.iter_mut().zip(&c.data).for_each(|(t, c)| *t += c);
            }
            let (w, inp, out, wr, br) = mlp.layer(i);
            let x = if i == 0 { &cache.input } else { &cache.post[i - 1] };
            gt_x(&mut grad[wr], &total.data, &x.data, n, inp, out, Mode::Add);
            add_column_sums(&mut grad[br], &total.data, out);
            if i > 0 {
                let mut c = Matrix::zeros(n, inp);
                g_w(&mut c.data, &total.data, w, n, inp, out, Mode::Replace);
                pointwise_with2(&mut c.data, &cache.pre[i - 1].data, &cache.post[i - 1].data, |v, z, a| {
                    v * act.first_from_output(z, a)
                });
                carry = Some(c);
            }
        }
    }
    Ok(value)
}

/// The input gradient `∂D/∂x` per sample (first backward only), used by tests and diagnostics.
pub fn input_gradient(mlp: &Mlp, cache: &MlpCache) -> Result<Matrix, LearnError> {
    let n = cache.input.rows;
    let mut scratch = vec![0.0; mlp.num_params()];
    let ones = Matrix { rows: n, cols: mlp.spec().output, data: vec![1.0; n * mlp.spec().output] };
    let dx = mlp.backward(cache, &ones, &mut scratch, true)?;
    Ok(dx.unwrap_or_default())
}
