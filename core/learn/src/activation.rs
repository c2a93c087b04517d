//! Activation functions with their first and second derivatives (the second is needed by the
//! gradient penalty's double backward).

use serde::{Deserialize, Serialize};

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
    pub fn value(self, z: f32) -> f32 {
        match self {
            Self::Elu => if z > 0.0 { z } else { z.exp_m1() },
            Self::Relu => z.max(0.0),
            Self::Tanh => z.tanh(),
            Self::Identity => z,
        }
    }

    /// φ'(z).
    #[inline]
    pub fn first(self, z: f32) -> f32 {
        match self {
            Self::Elu => if z > 0.0 { 1.0 } else { z.exp() },
            Self::Relu => if z > 0.0 { 1.0 } else { 0.0 },
            Self::Tanh => 1.0 - z.tanh().powi(2),
            Self::Identity => 1.0,
        }
    }

    /// φ''(z).
    #[inline]
    pub fn second(self, z: f32) -> f32 {
        match self {
            Self::Elu => if z > 0.0 { 0.0 } else { z.exp() },
            Self::Relu | Self::Identity => 0.0,
            Self::Tanh => {
                let t = z.tanh();
                -2.0 * t * (1.0 - t * t)
            }
        }
    }

    /// `true` when φ'' is zero everywhere (the double backward can skip its terms).
    pub fn is_piecewise_linear(self) -> bool {
        matches!(self, Self::Relu | Self::Identity)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            }
        }
    }

    #[test]
    fn elu_is_continuous_and_negative_saturating() {
        assert_eq!(Activation::Elu.value(0.0), 0.0);
        assert!((Activation::Elu.value(-20.0) + 1.0).abs() < 1e-6);
    }
}
