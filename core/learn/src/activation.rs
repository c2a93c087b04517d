//! Activation functions with their first and second derivatives (the second is needed by the
//! gradient penalty's double backward).

use serde::{Deserialize, Serialize};

use crate::real::Real;

/// A pointwise activation. Derivatives are taken with respect to the pre-activation `z`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// `z` for `z > 0`, `eᶻ − 1` otherwise (α = 1, as `torch.nn.ELU`).
    Elu,
    /// `max(z, 0)`; its derivative at 0 is taken as 0, as in PyTorch.
    Relu,
    /// `tanh(z)`.
    Tanh,
    /// `z`.
    Identity,
}

impl Activation {
    /// φ(z).
    #[inline]
    pub fn value<T: Real>(self, z: T) -> T {
        let zero = T::of(0.0);
        match self {
            Self::Elu => {
                if z > zero {
                    z
                } else {
                    z.exp_m1()
                }
            }
            Self::Relu => {
                if z > zero {
                    z
                } else {
                    zero
                }
            }
            Self::Tanh => z.tanh(),
            Self::Identity => z,
        }
    }

    /// φ'(z).
    #[inline]
    pub fn first<T: Real>(self, z: T) -> T {
        let (zero, one) = (T::of(0.0), T::of(1.0));
        match self {
            Self::Elu => {
                if z > zero {
                    one
                } else {
                    z.exp()
                }
            }
            Self::Relu => {
                if z > zero {
                    one
                } else {
                    zero
                }
            }
            Self::Tanh => {
                let t = z.tanh();
                one - t * t
            }
            Self::Identity => one,
        }
    }

    /// φ'(z) from z and the already computed a = φ(z), without transcendental calls
    /// (ELU: a + 1 for z ≤ 0; tanh: 1 − a²), for backward passes over cached activations.
    #[inline]
    pub fn first_from_output<T: Real>(self, z: T, a: T) -> T {
        let (zero, one) = (T::of(0.0), T::of(1.0));
        match self {
            Self::Elu => {
                if z > zero {
                    one
                } else {
                    a + one
                }
            }
            Self::Relu => {
                if z > zero {
                    one
                } else {
                    zero
                }
            }
            Self::Tanh => one - a * a,
            Self::Identity => one,
        }
    }

    /// φ''(z).
    #[inline]
    pub fn second<T: Real>(self, z: T) -> T {
        let zero = T::of(0.0);
        match self {
            Self::Elu => {
                if z > zero {
                    zero
                } else {
                    z.exp()
                }
            }
            Self::Relu | Self::Identity => zero,
            Self::Tanh => {
                let t = z.tanh();
                T::of(-2.0) * t * (T::of(1.0) - t * t)
            }
        }
    }

    /// φ applied in place to a slice of f32 pre-activations (the batched forward pass). The
    /// same function as [`Activation::value`]; ELU's eᶻ − 1 comes from the branch-free
    /// [`expm1_nonpositive`], which the compiler vectorizes (libm's scalar `expm1f` call was the
    /// largest single cost of the forward pass). NaN stays NaN.
    pub fn apply_f32(self, xs: &mut [f32]) {
        let elu = |x: &mut f32| *x = if *x > 0.0 || x.is_nan() { *x } else { expm1_nonpositive(*x) };
        match self {
            // Sixteen at a time: the polynomials are long chains of dependent operations, and
            // a fixed block lets the compiler interleave four vectors' chains (the same
            // operations per element, so the same results as one at a time).
            Self::Elu => {
                let mut blocks = xs.chunks_exact_mut(ELU_BLOCK);
                for block in &mut blocks {
                    block.iter_mut().for_each(elu);
                }
                blocks.into_remainder().iter_mut().for_each(elu);
            }
            Self::Relu => xs.iter_mut().for_each(|x| *x = if *x > 0.0 || x.is_nan() { *x } else { 0.0 }),
            Self::Tanh => xs.iter_mut().for_each(|x| *x = x.tanh()),
            Self::Identity => {}
        }
    }

    /// `true` when φ'' is zero everywhere (the double backward can skip its terms).
    pub fn is_piecewise_linear(self) -> bool {
        matches!(self, Self::Relu | Self::Identity)
    }
}

/// Elements per block of [`Activation::apply_f32`]'s ELU loop.
const ELU_BLOCK: usize = 16;

/// eᶻ − 1 for z ≤ 0 in f32, branch-free: a degree-8 Taylor polynomial of expm1 for
/// z > −0.35 (no cancellation near 0), else 2ⁿ·p(r) − 1 with n = round(z/ln 2), r = z − n·ln 2
/// (two-part ln 2) and p the degree-7 Taylor polynomial of eʳ on |r| ≤ ln2/2. Both truncation
/// errors are below 1e-8 relative, so the result is within a few ulp of libm's `expm1f`
/// (tested). Inputs below −87 give −1 (e⁻⁸⁷ is below f32 precision of 1).
#[inline(always)]
pub fn expm1_nonpositive(z: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_145_75;
    const LN2_LO: f32 = 1.428_606_8e-6;
    const ROUND: f32 = 12_582_912.0; // 1.5·2²³: adding it rounds to an integer
    let z = z.max(-87.0);
    let small = z
        * (1.0
            + z * (0.5
                + z * (1.0 / 6.0
                    + z * (1.0 / 24.0
                        + z * (1.0 / 120.0
                            + z * (1.0 / 720.0 + z * (1.0 / 5040.0 + z * (1.0 / 40320.0))))))));
    let t = z * LOG2E + ROUND;
    let n = t - ROUND;
    let r = (z - n * LN2_HI) - n * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0
                    + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    let n_int = t.to_bits().wrapping_sub(ROUND.to_bits()) as i32;
    let scale = f32::from_bits(((n_int + 127) << 23) as u32);
    let large = p * scale - 1.0;
    if z > -0.35 { small } else { large }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polynomial eᶻ − 1 is within 4 ulp-level relative error (5e-7) of the f64 value on a
    /// dense grid of [−100, 0], exact at 0, −1 far out; `apply_f32` equals `value` up to that
    /// error for every activation and keeps NaN.
    #[test]
    fn fast_expm1_matches_f64_and_apply_matches_value() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let z = -100.0 * i as f32 / 200_000.0;
            let want = (z as f64).exp_m1();
            let got = expm1_nonpositive(z) as f64;
            let rel = (got - want).abs() / want.abs().max(1e-30);
            worst = worst.max(if want == 0.0 { got.abs() } else { rel });
        }
        assert!(worst < 5e-7, "worst relative error {worst:e}");
        assert_eq!(expm1_nonpositive(0.0), 0.0);
        assert_eq!(expm1_nonpositive(-1e4), -1.0);
        let tiny = -1e-20f32;
        assert_eq!(expm1_nonpositive(tiny), tiny);
        for act in [Activation::Elu, Activation::Relu, Activation::Tanh, Activation::Identity] {
            let zs: Vec<f32> = (-40..40).map(|i| i as f32 * 0.173).collect();
            let mut out = zs.clone();
            act.apply_f32(&mut out);
            for (z, a) in zs.iter().zip(&out) {
                let want = act.value(*z);
                assert!((a - want).abs() <= 5e-7 * want.abs().max(1.0), "{act:?}({z}) = {a} vs {want}");
            }
            let mut nan = [f32::NAN];
            act.apply_f32(&mut nan);
            assert!(nan[0].is_nan(), "{act:?} must keep NaN");
            // Blocks and the remainder give the same bits as one element at a time (80 values:
            // five blocks of 16 for ELU, then slices of one, which take the remainder path).
            let single: Vec<u32> = zs
                .iter()
                .map(|z| {
                    let mut one = [*z];
                    act.apply_f32(&mut one);
                    one[0].to_bits()
                })
                .collect();
            assert_eq!(out.iter().map(|a| a.to_bits()).collect::<Vec<_>>(), single, "{act:?}");
        }
    }

    /// Central differences of φ and φ' in f64 against the analytic φ' and φ''.
    #[test]
    fn derivatives_match_finite_differences() {
        let h = 1e-3f32;
        for act in [Activation::Elu, Activation::Relu, Activation::Tanh, Activation::Identity] {
            for &z in &[-2.3f32, -0.7, -0.05, 0.04, 0.6, 1.9] {
                let d1 = (act.value(z + h) as f64 - act.value(z - h) as f64) / (2.0 * h as f64);
                let d2 = (act.first(z + h) as f64 - act.first(z - h) as f64) / (2.0 * h as f64);
                assert!((d1 - act.first(z) as f64).abs() < 2e-3, "{act:?} φ' at {z}");
                assert!((d2 - act.second(z) as f64).abs() < 2e-3, "{act:?} φ'' at {z}");
                assert!((act.first_from_output(z, act.value(z)) - act.first(z)).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn elu_is_continuous_and_negative_saturating() {
        assert_eq!(Activation::Elu.value(0.0f32), 0.0);
        assert!((Activation::Elu.value(-20.0f32) + 1.0).abs() < 1e-6);
    }
}
