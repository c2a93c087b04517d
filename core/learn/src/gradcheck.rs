//! Finite-difference checks of every gradient in the crate against f64 references.
//!
//! Each check perturbs every parameter (or loss input) of an f64 reference by ±ε = 1e-6,
//! takes the central difference and compares it with the crate's f32 analytic gradient.
//! Tolerance: max |analytic − numeric| ≤ 1e-4 · max|numeric| (f32 rounding of the
//! analytic side is ≈ 1e-7 relative per operation; measured errors are printed with
//! `--nocapture`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::activation::Activation;
use crate::linalg::Matrix;
use crate::losses::{self, DiscObjective, PolicyLossInput};
use crate::mlp::{Mlp, MlpSpec};
use crate::penalty::gradient_penalty;

const EPS: f64 = 1e-6;
const TOL: f64 = 1e-4;

/// Central differences of `f` at `x0`, compared with `analytic`; returns the max error after
/// asserting the tolerance.
fn check(name: &str, analytic: &[f32], x0: &[f64], f: impl Fn(&[f64]) -> f64) -> f64 {
    assert_eq!(analytic.len(), x0.len(), "{name}: gradient length");
    let mut x = x0.to_vec();
    let mut max_err = 0.0f64;
    let mut max_g = 0.0f64;
    for i in 0..x.len() {
        x[i] = x0[i] + EPS;
        let up = f(&x);
        x[i] = x0[i] - EPS;
        let down = f(&x);
        x[i] = x0[i];
        let num = (up - down) / (2.0 * EPS);
        max_err = max_err.max((num - analytic[i] as f64).abs());
        max_g = max_g.max(num.abs());
    }
    println!("{name}: max |analytic − numeric| = {max_err:.2e} (max |grad| {max_g:.2e})");
    assert!(max_err <= TOL * max_g, "{name}: max error {max_err:e} for max gradient {max_g:e}");
    assert!(max_g > 1e-3, "{name}: gradient is trivially zero");
    max_err
}

/// f64 reference forward of an MLP in the crate's parameter layout; returns every layer's
/// pre-activation.
fn ref_forward(spec: &MlpSpec, p: &[f64], x: &[f64], n: usize) -> Vec<Vec<f64>> {
    let mut widths = vec![spec.input];
    widths.extend(&spec.hidden);
    widths.push(spec.output);
    let mut off = 0;
    let mut a = x.to_vec();
    let mut pres = Vec::new();
    for l in 0..widths.len() - 1 {
        let (inp, out) = (widths[l], widths[l + 1]);
        let (w, b) = (&p[off..off + inp * out], &p[off + inp * out..off + inp * out + out]);
        off += inp * out + out;
        let mut z = vec![0.0; n * out];
        for s in 0..n {
            for o in 0..out {
                z[s * out + o] = b[o] + (0..inp).map(|i| w[o * inp + i] * a[s * inp + i]).sum::<f64>();
            }
        }
        a = z.iter().map(|v| spec.activation.value(*v)).collect();
        pres.push(z);
    }
    pres
}

/// f64 reference of ∂D/∂x for a 1-output MLP (naive first backward).
fn ref_input_grad(spec: &MlpSpec, p: &[f64], x: &[f64], n: usize) -> Vec<f64> {
    let pres = ref_forward(spec, p, x, n);
    let mut widths = vec![spec.input];
    widths.extend(&spec.hidden);
    widths.push(1);
    let mut offs = vec![0];
    for l in 0..widths.len() - 1 {
        offs.push(offs[l] + widths[l] * widths[l + 1] + widths[l + 1]);
    }
    let mut delta = vec![1.0; n];
    for l in (0..widths.len() - 1).rev() {
        let (inp, out) = (widths[l], widths[l + 1]);
        let w = &p[offs[l]..offs[l] + inp * out];
        let mut g = vec![0.0; n * inp];
        for s in 0..n {
            for i in 0..inp {
                let mut v = (0..out).map(|o| delta[s * out + o] * w[o * inp + i]).sum::<f64>();
                if l > 0 {
                    v *= spec.activation.first(pres[l - 1][s * inp + i]);
                }
                g[s * inp + i] = v;
            }
        }
        delta = g;
    }
    delta
}

fn random(rng: &mut ChaCha8Rng, n: usize, scale: f32) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

fn to64(v: &[f32]) -> Vec<f64> {
    v.iter().map(|x| *x as f64).collect()
}

/// Every activation through a 3-layer MLP: parameter and input gradients of
/// L = Σ c·y + ½Σ y².
#[test]
fn mlp_backward_matches_finite_differences() {
    for act in [Activation::Elu, Activation::Relu, Activation::Tanh, Activation::Identity] {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let spec = MlpSpec { input: 5, hidden: vec![6, 4], output: 3, activation: act };
        let mlp = Mlp::new(spec.clone(), &mut rng);
        let n = 4;
        let x = random(&mut rng, n * 5, 1.5);
        let c = random(&mut rng, n * 3, 1.0);
        let loss = |p: &[f64], x: &[f64]| {
            let y = ref_forward(&spec, p, x, n).pop().unwrap();
            y.iter().zip(&c).map(|(y, c)| *c as f64 * y + 0.5 * y * y).sum::<f64>()
        };
        let cache = mlp.forward(Matrix { rows: n, cols: 5, data: x.clone() }).unwrap();
        let dout: Vec<f32> = cache.output().data.iter().zip(&c).map(|(y, c)| c + y).collect();
        let mut grad = vec![0.0; mlp.num_params()];
        let dx =
            mlp.backward(&cache, &Matrix { rows: n, cols: 3, data: dout }, &mut grad, true).unwrap().unwrap();
        let (p64, x64) = (to64(mlp.params()), to64(&x));
        check(&format!("mlp {act:?} params"), &grad, &p64, |p| loss(p, &x64));
        check(&format!("mlp {act:?} input"), &dx.data, &x64, |x| loss(&p64, x));
    }
}

/// Gradient penalty `c·mean‖∂D/∂x‖²` w.r.t. every parameter, for ELU, ReLU and tanh, three
/// hidden layers (so every step of the double backward is exercised).
#[test]
fn gradient_penalty_parameter_gradient_matches_finite_differences() {
    for act in [Activation::Elu, Activation::Relu, Activation::Tanh] {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let spec = MlpSpec { input: 7, hidden: vec![6, 5, 4], output: 1, activation: act };
        let mlp = Mlp::new(spec.clone(), &mut rng);
        let n = 5;
        let x = random(&mut rng, n * 7, 1.5);
        let coef = 0.7f32;
        let cache = mlp.forward(Matrix { rows: n, cols: 7, data: x.clone() }).unwrap();
        let mut grad = vec![0.0; mlp.num_params()];
        let value = gradient_penalty(&mlp, &cache, coef, &mut grad).unwrap();
        let x64 = to64(&x);
        let penalty = |p: &[f64]| {
            let g = ref_input_grad(&spec, p, &x64, n);
            coef as f64 * g.iter().map(|v| v * v).sum::<f64>() / n as f64
        };
        let p64 = to64(mlp.params());
        let g = crate::penalty::input_gradient(&mlp, &cache).unwrap();
        let g_ref = ref_input_grad(&spec, &p64, &x64, n);
        assert!(g.data.iter().zip(&g_ref).all(|(a, b)| (*a as f64 - b).abs() < 1e-5), "∂D/∂x");
        assert!((value as f64 - penalty(&p64)).abs() < 1e-5 * penalty(&p64).max(1.0), "penalty value");
        check(&format!("gradient penalty {act:?}"), &grad, &p64, penalty);
    }
}

/// PPO policy loss (clipped surrogate − entropy bonus) w.r.t. means and std, with ratios on both
/// sides of the clip range.
#[test]
fn policy_loss_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (n, na) = (12, 3);
    let mean = random(&mut rng, n * na, 1.0);
    let std: Vec<f32> = (0..na).map(|_| rng.random_range(0.5..1.5)).collect();
    let actions = random(&mut rng, n * na, 1.5);
    let logp: Vec<f32> = (0..n)
        .map(|i| losses::gaussian_log_prob(&mean[i * na..(i + 1) * na], &std, &actions[i * na..(i + 1) * na]))
        .collect();
    // Old log-probs offset so that ratios spread over [0.55, 1.65]: some clipped, some not.
    let old: Vec<f32> =
        logp.iter().enumerate().map(|(i, l)| l - (0.5 - i as f32 / n as f32 + 0.013)).collect();
    let adv = random(&mut rng, n, 2.0);
    let f32_out = losses::policy_loss(&PolicyLossInput {
        mean: &mean,
        std: &std,
        actions: &actions,
        old_log_prob: &old,
        advantages: &adv,
        clip: 0.2,
        entropy_coef: 0.01,
    });
    let (a64, o64, adv64) = (to64(&actions), to64(&old), to64(&adv));
    let eval = |m: &[f64], s: &[f64]| {
        let out = losses::policy_loss(&PolicyLossInput {
            mean: m,
            std: s,
            actions: &a64,
            old_log_prob: &o64,
            advantages: &adv64,
            clip: 0.2,
            entropy_coef: 0.01,
        });
        out.surrogate - 0.01 * out.entropy
    };
    let (m64, s64) = (to64(&mean), to64(&std));
    check("ppo policy loss / mean", &f32_out.d_mean, &m64, |m| eval(m, &s64));
    check("ppo policy loss / std", &f32_out.d_std, &s64, |s| eval(&m64, s));
}

/// Clipped value loss and L2C2 smoothness loss.
#[test]
fn value_and_smoothness_losses_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = 16;
    let v = random(&mut rng, n, 1.0);
    // Old values spread so that v − v_old falls inside and outside ±0.2, on both sides of R.
    let old: Vec<f32> = v.iter().enumerate().map(|(i, x)| x - (i as f32 - 7.6) * 0.1).collect();
    let ret: Vec<f32> = v.iter().enumerate().map(|(i, x)| x + if i % 2 == 0 { 0.5 } else { -0.5 }).collect();
    let (o64, r64) = (to64(&old), to64(&ret));
    let mut grads = Vec::new();
    for clip in [Some(0.2), None] {
        let (_, g) = losses::value_loss(&v, &old, &ret, clip, 1.0);
        check(&format!("value loss clip {clip:?}"), &g, &to64(&v), |x| {
            losses::value_loss(x, &o64, &r64, clip, 1.0).0
        });
        grads.push(g);
    }
    assert_ne!(grads[0], grads[1], "the data must exercise the clipped branch");
    let y2 = random(&mut rng, n, 1.0);
    let (_, ga, gb) = losses::smoothness_loss(&v, &y2, 0.3);
    let (v64, y64) = (to64(&v), to64(&y2));
    check("l2c2 / y", &ga, &v64, |x| losses::smoothness_loss(x, &y64, 0.3).0);
    check("l2c2 / y mixed", &gb, &y64, |x| losses::smoothness_loss(&v64, x, 0.3).0);
}

/// The behaviour-cloning loss toward reference actions, with unlabelled rows that must pass no
/// gradient; and its value against a hand computation.
#[test]
fn reference_action_loss_matches_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (n, a) = (6, 3);
    let mean = random(&mut rng, n * a, 2.0);
    let reference = random(&mut rng, n * a, 2.0);
    let present = [true, false, true, true, false, true];
    let (_, g) = losses::reference_action_loss(&mean, &reference, &present, a, 0.7);
    let r64 = to64(&reference);
    check("reference action loss / mean", &g, &to64(&mean), |m| {
        losses::reference_action_loss(m, &r64, &present, a, 0.7).0
    });
    for (row, on) in present.iter().enumerate() {
        let zero = g[row * a..(row + 1) * a].iter().all(|v| *v == 0.0);
        assert_eq!(zero, !on, "row {row}: gradient only on labelled rows");
    }
    // Two rows, one labelled: 0.5 · (1/2) · (1/2) · ((1 − 0)² + (3 − 1)²) = 0.625.
    let (loss, _) = losses::reference_action_loss(
        &[1.0f32, 3.0, 9.0, 9.0],
        &[0.0, 1.0, 0.0, 0.0],
        &[true, false],
        2,
        0.5,
    );
    assert!((loss - 0.625).abs() < 1e-9, "{loss}");
}

/// Both discriminator objectives w.r.t. expert and policy logits.
#[test]
fn disc_losses_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let e = random(&mut rng, 10, 3.0);
    let p = random(&mut rng, 8, 3.0);
    let (e64, p64) = (to64(&e), to64(&p));
    for obj in [DiscObjective::Bce, DiscObjective::LeastSquares] {
        let (_, ge, gp) = losses::disc_loss(obj, &e, &p);
        check(&format!("{obj:?} / expert"), &ge, &e64, |x| losses::disc_loss(obj, x, &p64).0);
        check(&format!("{obj:?} / policy"), &gp, &p64, |x| losses::disc_loss(obj, &e64, x).0);
    }
}

/// The paper's style reward −log(1 − σ(l)) in its safe form equals the literal form where the
/// literal one is computable, and stays finite where it is not; the release's reward is
/// 0.5·max(0, 1 − ¼(l − 1)²).
#[test]
fn style_rewards_match_their_formulas() {
    for l in [-5.0f32, -0.3, 0.0, 0.8, 4.0] {
        let literal = -(1.0 - 1.0 / (1.0 + (-l as f64).exp())).ln();
        assert!((losses::style_reward(DiscObjective::Bce, l) as f64 - literal).abs() < 1e-5);
    }
    assert!(losses::style_reward(DiscObjective::Bce, 200.0).is_finite());
    assert_eq!(losses::style_reward(DiscObjective::LeastSquares, 1.0), 0.5);
    assert_eq!(losses::style_reward(DiscObjective::LeastSquares, -1.0), 0.0);
    assert!((losses::style_reward(DiscObjective::LeastSquares, 0.0) - 0.375).abs() < 1e-7);
}
