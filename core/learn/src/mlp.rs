//! Multi-layer perceptron on faer: batched forward with cached activations and an explicit
//! backward pass.
//!
//! Parameters live in one flat vector, layer after layer, each layer's weight (row-major
//! `out × in`, as `torch.nn.Linear`) followed by its bias; gradients use the same layout, so
//! the optimizer, gradient clipping and checkpoints treat a network as one slice.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::activation::Activation;
use crate::error::LearnError;
use crate::linalg::{Matrix, Mode, add_column_sums, g_w, gt_x, x_wt};

/// Elements per parallel chunk for pointwise operations.
const POINTWISE_CHUNK: usize = 1 << 14;

/// Shape of an MLP: `input → hidden… → output`, the hidden activation after every hidden
/// layer and none after the output layer.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MlpSpec {
    /// Input width.
    pub input: usize,
    /// Hidden widths, first to last.
    pub hidden: Vec<usize>,
    /// Output width.
    pub output: usize,
    /// Activation after each hidden layer.
    pub activation: Activation,
}

/// How a layer's parameters are initialised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Init {
    /// PyTorch's `nn.Linear` default: weight and bias ~ U(−1/√in, 1/√in).
    TorchDefault,
    /// Weight ~ U(−scale, scale), bias 0 (the release's discriminator layers after the first).
    Uniform(f32),
}

/// Where one layer's parameters sit in the flat vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Layer {
    inp: usize,
    out: usize,
    w: usize,
    b: usize,
}

/// A multi-layer perceptron with its parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    spec: MlpSpec,
    layers: Vec<Layer>,
    params: Vec<f32>,
}

/// Activations of one batched forward pass, kept for the backward pass.
#[derive(Clone, Debug)]
pub struct MlpCache {
    /// The input batch.
    pub input: Matrix,
    /// Pre-activations `z` of every layer; the last one is the network output.
    pub pre: Vec<Matrix>,
    /// Post-activations `φ(z)` of every hidden layer.
    pub post: Vec<Matrix>,
}

impl MlpCache {
    /// The network output (`batch × output`).
    pub fn output(&self) -> &Matrix {
        self.pre.last().expect("an MLP has at least one layer")
    }
}

fn layout(spec: &MlpSpec) -> (Vec<Layer>, usize) {
    let mut widths = vec![spec.input];
    widths.extend(&spec.hidden);
    widths.push(spec.output);
    let mut off = 0;
    let layers = widths
        .windows(2)
        .map(|w| {
            let l = Layer { inp: w[0], out: w[1], w: off, b: off + w[0] * w[1] };
            off = l.b + l.out;
            l
        })
        .collect();
    (layers, off)
}

impl Mlp {
    /// A network with every layer initialised as PyTorch's default.
    pub fn new(spec: MlpSpec, rng: &mut ChaCha8Rng) -> Self {
        Self::with_init(spec, rng, |_| Init::TorchDefault)
    }

    /// A network whose layer `i` (0 = first) is initialised by `init(i)`, drawing from `rng`
    /// layer by layer, weights before biases.
    pub fn with_init(spec: MlpSpec, rng: &mut ChaCha8Rng, init: impl Fn(usize) -> Init) -> Self {
        let (layers, len) = layout(&spec);
        let mut params = vec![0.0f32; len];
        for (i, l) in layers.iter().enumerate() {
            let (wscale, bscale) = match init(i) {
                Init::TorchDefault => {
                    let s = 1.0 / (l.inp as f32).sqrt();
                    (s, s)
                }
                Init::Uniform(s) => (s, 0.0),
            };
            for p in &mut params[l.w..l.b] {
                *p = rng.random_range(-1.0f32..1.0) * wscale;
            }
            for p in &mut params[l.b..l.b + l.out] {
                *p = if bscale > 0.0 { rng.random_range(-1.0f32..1.0) * bscale } else { 0.0 };
            }
        }
        Self { spec, layers, params }
    }

    /// Rebuilds a network from its spec and flat parameters (e.g. from a checkpoint).
    pub fn from_params(spec: MlpSpec, params: Vec<f32>) -> Result<Self, LearnError> {
        let (layers, len) = layout(&spec);
        if params.len() != len {
            return Err(LearnError::Shape {
                what: format!("parameters of MLP {spec:?}"),
                expected: format!("{len} values"),
                got: format!("{} values", params.len()),
            });
        }
        Ok(Self { spec, layers, params })
    }

    /// The network's shape.
    pub fn spec(&self) -> &MlpSpec {
        &self.spec
    }

    /// All parameters, flat.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// All parameters, flat and mutable (for the optimizer).
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.params.len()
    }

    /// Every layer's `(inputs, outputs, weight, bias)`, first to last; the weight row-major
    /// `outputs × inputs`.
    pub fn layer_params(&self) -> Vec<(usize, usize, &[f32], &[f32])> {
        self.layers
            .iter()
            .map(|l| (l.inp, l.out, &self.params[l.w..l.b], &self.params[l.b..l.b + l.out]))
            .collect()
    }

    /// Range of the output layer's parameters in the flat vector (its "head").
    pub fn head_range(&self) -> std::ops::Range<usize> {
        let l = self.layers[self.layers.len() - 1];
        l.w..l.b + l.out
    }

    /// Weight `out × in` and bias of layer `i`.
    fn wb(&self, i: usize) -> (&[f32], &[f32]) {
        let l = self.layers[i];
        (&self.params[l.w..l.b], &self.params[l.b..l.b + l.out])
    }

    /// Batched forward pass keeping every activation.
    pub fn forward(&self, input: Matrix) -> Result<MlpCache, LearnError> {
        input.expect_cols(self.spec.input, "MLP input")?;
        let n = input.rows;
        let mut pre = Vec::with_capacity(self.layers.len());
        let mut post: Vec<Matrix> = Vec::with_capacity(self.layers.len() - 1);
        for (i, l) in self.layers.iter().enumerate() {
            let x = if i == 0 { &input } else { &post[i - 1] };
            let (w, b) = self.wb(i);
            let mut z = Matrix::zeros(n, l.out);
            for row in z.data.chunks_exact_mut(l.out) {
                row.copy_from_slice(b);
            }
            x_wt(&mut z.data, &x.data, w, n, l.inp, l.out, Mode::Add);
            if i + 1 < self.layers.len() {
                let act = self.spec.activation;
                let mut a = z.clone();
                pointwise_slices(&mut a.data, |chunk| act.apply_f32(chunk));
                post.push(a);
            }
            pre.push(z);
        }
        Ok(MlpCache { input, pre, post })
    }

    /// Batched forward pass returning only the output.
    pub fn predict(&self, input: &Matrix) -> Result<Matrix, LearnError> {
        let mut cache = self.forward(input.clone())?;
        Ok(cache.pre.pop().expect("an MLP has at least one layer"))
    }

    /// Backward pass: adds ∂L/∂θ to `grad` (flat, same layout as the parameters) given
    /// `dout` = ∂L/∂output, and returns ∂L/∂input when `want_input_grad`.
    pub fn backward(
        &self,
        cache: &MlpCache,
        dout: &Matrix,
        grad: &mut [f32],
        want_input_grad: bool,
    ) -> Result<Option<Matrix>, LearnError> {
        let n = cache.input.rows;
        dout.expect_cols(self.spec.output, "MLP output gradient")?;
        if dout.rows != n || grad.len() != self.params.len() {
            return Err(LearnError::Shape {
                what: "MLP backward".into(),
                expected: format!("{n} gradient rows and {} parameters", self.params.len()),
                got: format!("{} rows and {} parameters", dout.rows, grad.len()),
            });
        }
        let mut dz = dout.clone();
        for i in (0..self.layers.len()).rev() {
            let l = self.layers[i];
            let x = if i == 0 { &cache.input } else { &cache.post[i - 1] };
            gt_x(&mut grad[l.w..l.b], &dz.data, &x.data, n, l.inp, l.out, Mode::Add);
            add_column_sums(&mut grad[l.b..l.b + l.out], &dz.data, l.out);
            if i == 0 && !want_input_grad {
                return Ok(None);
            }
            let mut da = Matrix::zeros(n, l.inp);
            g_w(&mut da.data, &dz.data, self.wb(i).0, n, l.inp, l.out, Mode::Replace);
            if i == 0 {
                return Ok(Some(da));
            }
            let act = self.spec.activation;
            let (z, a) = (&cache.pre[i - 1].data, &cache.post[i - 1].data);
            pointwise_with2(&mut da.data, z, a, |g, z, a| g * act.first_from_output(z, a));
            dz = da;
        }
        unreachable!("the loop returns at layer 0")
    }

    /// Layer `i`'s weight (row-major `out × in`), bias and shape, for the penalty's double
    /// backward.
    pub(crate) fn layer(
        &self,
        i: usize,
    ) -> (&[f32], usize, usize, std::ops::Range<usize>, std::ops::Range<usize>) {
        let l = self.layers[i];
        (&self.params[l.w..l.b], l.inp, l.out, l.w..l.b, l.b..l.b + l.out)
    }

    /// Number of linear layers.
    pub fn num_layers(&self) -> usize {
        self.layers.len()
    }
}

/// `f` over fixed-size chunks of `v`, in parallel when `v` spans more than one chunk.
pub(crate) fn pointwise_slices(v: &mut [f32], f: impl Fn(&mut [f32]) + Sync) {
    if v.len() <= POINTWISE_CHUNK {
        f(v);
    } else {
        v.par_chunks_mut(POINTWISE_CHUNK).for_each(&f);
    }
}

/// `v ← f(v, w, x)` element by element, in fixed-size parallel chunks.
pub(crate) fn pointwise_with2(v: &mut [f32], w: &[f32], x: &[f32], f: impl Fn(f32, f32, f32) -> f32 + Sync) {
    debug_assert!(v.len() == w.len() && v.len() == x.len());
    if v.len() <= POINTWISE_CHUNK {
        v.iter_mut().zip(w).zip(x).for_each(|((a, b), c)| *a = f(*a, *b, *c));
    } else {
        v.par_chunks_mut(POINTWISE_CHUNK)
            .zip(w.par_chunks(POINTWISE_CHUNK))
            .zip(x.par_chunks(POINTWISE_CHUNK))
            .for_each(|((c, d), e)| c.iter_mut().zip(d).zip(e).for_each(|((a, b), c)| *a = f(*a, *b, *c)));
    }
}

/// `v ← f(v, w)` element by element, in fixed-size parallel chunks.
pub(crate) fn pointwise_with(v: &mut [f32], w: &[f32], f: impl Fn(f32, f32) -> f32 + Sync) {
    debug_assert_eq!(v.len(), w.len());
    if v.len() <= POINTWISE_CHUNK {
        v.iter_mut().zip(w).for_each(|(x, y)| *x = f(*x, *y));
    } else {
        v.par_chunks_mut(POINTWISE_CHUNK)
            .zip(w.par_chunks(POINTWISE_CHUNK))
            .for_each(|(c, d)| c.iter_mut().zip(d).for_each(|(x, y)| *x = f(*x, *y)));
    }
}
