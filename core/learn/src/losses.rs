//! Loss functions on network outputs, each returning its value and its gradient with respect
//! to those outputs. Written once, generic over [`Real`], so the f64 instantiation serves as
//! the reference the f32 one is checked against by finite differences (`gradcheck`).

pub use crate::real::Real;

fn max<T: Real>(a: T, b: T) -> T {
    if a > b { a } else { b }
}
fn min<T: Real>(a: T, b: T) -> T {
    if a < b { a } else { b }
}

/// `ln(1 + eˣ)` without overflow.
pub fn softplus<T: Real>(x: T) -> T {
    let z = T::of(0.0);
    max(x, z) + (-(if x > z { x } else { -x })).exp().ln_1p()
}

/// The logistic function, stable for large |x|.
pub fn sigmoid<T: Real>(x: T) -> T {
    let one = T::of(1.0);
    if x >= T::of(0.0) {
        one / (one + (-x).exp())
    } else {
        let e = x.exp();
        e / (one + e)
    }
}

const HALF_LN_2PI: f64 = 0.918_938_533_204_672_7;

/// Log-density of a diagonal Gaussian `N(μ, diag σ²)` at `a`, all rows of width `std.len()`.
pub fn gaussian_log_prob<T: Real>(mean: &[T], std: &[T], action: &[T]) -> T {
    let mut s = T::of(0.0);
    for ((m, sd), a) in mean.iter().zip(std).zip(action) {
        let d = (*a - *m) / *sd;
        s = s - T::of(0.5) * d * d - sd.ln() - T::of(HALF_LN_2PI);
    }
    s
}

/// Entropy of a diagonal Gaussian with standard deviations `std`.
pub fn gaussian_entropy<T: Real>(std: &[T]) -> T {
    std.iter().fold(T::of(0.0), |acc, s| acc + T::of(0.5 + HALF_LN_2PI) + s.ln())
}

/// `KL(N(μ₀,σ₀) ‖ N(μ₁,σ₁))` for one sample (the adaptive learning rate's statistic).
pub fn gaussian_kl(mean_old: &[f32], std_old: &[f32], mean_new: &[f32], std_new: &[f32]) -> f64 {
    let mut kl = 0.0f64;
    for j in 0..mean_old.len() {
        let (m0, s0, m1, s1) = (mean_old[j] as f64, std_old[j] as f64, mean_new[j] as f64, std_new[j] as f64);
        kl += (s1 / s0).ln() + (s0 * s0 + (m0 - m1).powi(2)) / (2.0 * s1 * s1) - 0.5;
    }
    kl
}

/// Inputs of the PPO policy loss for one minibatch (rows of width `std.len()`).
pub struct PolicyLossInput<'a, T> {
    /// Current policy means, `N × A`.
    pub mean: &'a [T],
    /// Current standard deviations, `A`.
    pub std: &'a [T],
    /// Actions taken, `N × A`.
    pub actions: &'a [T],
    /// Log-probabilities under the rollout policy, `N`.
    pub old_log_prob: &'a [T],
    /// Advantages, `N`.
    pub advantages: &'a [T],
    /// Ratio clip ε (0.2).
    pub clip: f64,
    /// Entropy coefficient (0.01).
    pub entropy_coef: f64,
}

/// Value and gradients of the PPO policy loss.
pub struct PolicyLoss<T> {
    /// Clipped surrogate `−mean min(ρA, clip(ρ)A)`.
    pub surrogate: f64,
    /// Mean entropy.
    pub entropy: f64,
    /// ∂(surrogate − c·entropy)/∂mean.
    pub d_mean: Vec<T>,
    /// ∂(surrogate − c·entropy)/∂std.
    pub d_std: Vec<T>,
}

/// PPO clipped surrogate plus entropy bonus: `L = −mean min(ρA, clip(ρ, 1±ε)A) − c·H`.
pub fn policy_loss<T: Real>(inp: &PolicyLossInput<'_, T>) -> PolicyLoss<T> {
    let na = inp.std.len();
    let n = inp.advantages.len();
    let inv_n = T::of(1.0 / n as f64);
    let (lo, hi) = (T::of(1.0 - inp.clip), T::of(1.0 + inp.clip));
    let mut d_mean = vec![T::of(0.0); n * na];
    let mut d_std = vec![T::of(0.0); na];
    let mut surrogate = 0.0f64;
    for i in 0..n {
        let row = i * na..(i + 1) * na;
        let (m, a) = (&inp.mean[row.clone()], &inp.actions[row.clone()]);
        let ratio = (gaussian_log_prob(m, inp.std, a) - inp.old_log_prob[i]).exp();
        let adv = inp.advantages[i];
        let unclipped = ratio * adv;
        let clipped = min(max(ratio, lo), hi) * adv;
        surrogate -= min(unclipped, clipped).f64();
        // The gradient flows through the unclipped term whenever it is the minimum.
        if unclipped <= clipped {
            let dlogp = -adv * ratio * inv_n;
            for j in 0..na {
                let sd = inp.std[j];
                let d = (a[j] - m[j]) / sd;
                d_mean[i * na + j] = dlogp * d / sd;
                d_std[j] = d_std[j] + dlogp * (d * d - T::of(1.0)) / sd;
            }
        }
    }
    let entropy = gaussian_entropy(inp.std).f64();
    for (d, s) in d_std.iter_mut().zip(inp.std) {
        *d = *d - T::of(inp.entropy_coef) / *s;
    }
    PolicyLoss { surrogate: surrogate / n as f64, entropy, d_mean, d_std }
}

/// Clipped value loss `coef·mean max((v − R)², (v_old + clip(v − v_old, ±c) − R)²)` over all
/// entries (samples × heads); `clip = None` gives the plain squared error. Returns the value and
/// ∂L/∂v.
pub fn value_loss<T: Real>(
    values: &[T],
    old_values: &[T],
    returns: &[T],
    clip: Option<f64>,
    coef: f64,
) -> (f64, Vec<T>) {
    let n = values.len();
    let scale = T::of(2.0 * coef / n as f64);
    let mut loss = 0.0f64;
    let mut grad = vec![T::of(0.0); n];
    for i in 0..n {
        let (v, r) = (values[i], returns[i]);
        let e = v - r;
        match clip {
            Some(c) => {
                let dv = v - old_values[i];
                let dv_c = min(max(dv, T::of(-c)), T::of(c));
                let ec = old_values[i] + dv_c - r;
                if e * e >= ec * ec {
                    loss += (e * e).f64();
                    grad[i] = scale * e;
                } else {
                    loss += (ec * ec).f64();
                    let inside = dv > T::of(-c) && dv < T::of(c);
                    grad[i] = if inside { scale * ec } else { T::of(0.0) };
                }
            }
            None => {
                loss += (e * e).f64();
                grad[i] = scale * e;
            }
        }
    }
    (coef * loss / n as f64, grad)
}

/// L2C2 smoothness term `coef·mean (y − ỹ)²` over all entries; returns the value and the
/// gradients with respect to `y` and `ỹ` (gradients flow through both, as released).
pub fn smoothness_loss<T: Real>(y: &[T], y_mixed: &[T], coef: f64) -> (f64, Vec<T>, Vec<T>) {
    let n = y.len().max(1);
    let scale = T::of(2.0 * coef / n as f64);
    let mut loss = 0.0f64;
    let mut g = Vec::with_capacity(y.len());
    for (a, b) in y.iter().zip(y_mixed) {
        let d = *a - *b;
        loss += (d * d).f64();
        g.push(scale * d);
    }
    let gm = g.iter().map(|v| -*v).collect();
    (coef * loss / n as f64, g, gm)
}

/// Which discriminator objective is optimised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscObjective {
    /// Paper (AMP, Peng et al. 2021): `−E_ref log σ(l) − E_π log(1 − σ(l))` on the logit `l`,
    /// evaluated as softplus terms.
    Bce,
    /// Release: least squares `E_ref (l − 1)² + E_π (l + 1)²`.
    LeastSquares,
}

/// Behaviour-cloning loss of the policy mean μ (`n × A`, row-major) toward reference actions â:
/// `coef · (1/n) Σ_i present_i · (1/A) Σ_j (μ_ij − â_ij)²`, summed over the rows that carry a
/// label and averaged over all `n` rows of the minibatch (so its weight follows the share of
/// labelled samples). Returns the loss and ∂loss/∂μ (zero on unlabelled rows).
pub fn reference_action_loss<T: Real>(
    mean: &[T],
    reference: &[T],
    present: &[bool],
    action_dim: usize,
    coef: f64,
) -> (f64, Vec<T>) {
    let n = present.len().max(1);
    let scale = 2.0 * coef / (n * action_dim.max(1)) as f64;
    let mut loss = 0.0f64;
    let mut g = vec![T::of(0.0); mean.len()];
    for row in (0..present.len()).filter(|&r| present[r]) {
        for j in row * action_dim..(row + 1) * action_dim {
            let d = mean[j] - reference[j];
            loss += (d * d).f64();
            g[j] = T::of(scale) * d;
        }
    }
    (coef * loss / (n * action_dim.max(1)) as f64, g)
}

/// Discriminator objective over logits on reference (`expert`) and policy samples; returns the
/// value and the gradients with respect to both logit vectors.
pub fn disc_loss<T: Real>(objective: DiscObjective, expert: &[T], policy: &[T]) -> (f64, Vec<T>, Vec<T>) {
    let (ne, np) = (T::of(1.0 / expert.len().max(1) as f64), T::of(1.0 / policy.len().max(1) as f64));
    let one = T::of(1.0);
    let mut loss = 0.0f64;
    let (ge, gp): (Vec<T>, Vec<T>) = match objective {
        DiscObjective::Bce => {
            for l in expert {
                loss += softplus(-*l).f64() * ne.f64();
            }
            for l in policy {
                loss += softplus(*l).f64() * np.f64();
            }
            (
                expert.iter().map(|l| (sigmoid(*l) - one) * ne).collect(),
                policy.iter().map(|l| sigmoid(*l) * np).collect(),
            )
        }
        DiscObjective::LeastSquares => {
            for l in expert {
                loss += ((*l - one) * (*l - one)).f64() * ne.f64();
            }
            for l in policy {
                loss += ((*l + one) * (*l + one)).f64() * np.f64();
            }
            (
                expert.iter().map(|l| T::of(2.0) * (*l - one) * ne).collect(),
                policy.iter().map(|l| T::of(2.0) * (*l + one) * np).collect(),
            )
        }
    };
    (loss, ge, gp)
}

/// Style reward from a discriminator logit.
///
/// * [`DiscObjective::Bce`] (paper): `−log(1 − D)` with `D = σ(l)`, evaluated as
///   `softplus(l)`, which never takes the log of 0.
/// * [`DiscObjective::LeastSquares`] (release): `0.5·max(0, 1 − 0.25 (l − 1)²)`.
pub fn style_reward(objective: DiscObjective, logit: f32) -> f32 {
    match objective {
        DiscObjective::Bce => softplus(logit),
        DiscObjective::LeastSquares => 0.5 * (1.0 - 0.25 * (logit - 1.0).powi(2)).max(0.0),
    }
}

/// `true` when the discriminator classifies a logit as "reference": σ(l) > ½ for BCE, and
/// nearer the reference target +1 than the policy target −1 for least squares — both `l > 0`.
pub fn says_reference(logit: f32) -> bool {
    logit > 0.0
}
