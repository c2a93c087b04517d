//! Which formulas a task's rewards follow, and how yaw errors are measured.

use physhsi_math::wrap_angle;
use serde::{Deserialize, Serialize};

/// Paper or release formulas (`form = "paper" | "official"` in a task's reward section).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardForm {
    /// The paper's appendix (with the intent fixes each task documents).
    Paper,
    /// The released code (spec §4).
    Official,
}

/// How yaw errors are measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum YawError {
    /// Wrapped to (−π, π]: the intent.
    Wrapped,
    /// atan2(a) − atan2(b) unwrapped, as the paper prints Δθ.
    Literal,
}

/// The yaw error `target − current` measured as `kind` says.
pub fn yaw_error(kind: YawError, target: f32, current: f32) -> f32 {
    match kind {
        YawError::Wrapped => wrap_angle(target - current),
        YawError::Literal => target - current,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headings_across_pi_are_close_only_when_wrapped() {
        let (a, b) = (179f32.to_radians(), -179f32.to_radians());
        assert!((yaw_error(YawError::Wrapped, b, a) - 2f32.to_radians()).abs() < 1e-5);
        assert!((yaw_error(YawError::Literal, b, a) + 358f32.to_radians()).abs() < 1e-5);
    }
}
