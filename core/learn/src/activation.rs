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
