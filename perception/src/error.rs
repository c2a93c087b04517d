//! The one error type of the crate: every variant names the offending field or input, its value
//! and what was expected.

/// Why a perception input or configuration was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PerceptionError {
    /// A configuration or model parameter is outside its valid range.
    #[error("invalid {field} = {value}: expected {expected}")]
    InvalidParameter {
        /// The parameter's name.
        field: &'static str,
        /// Its value, formatted.
        value: String,
        /// What a valid value looks like.
        expected: &'static str,
    },
    /// A pose (or a vector inside one) contains NaN or infinity.
    #[error("{what} is not finite (contains NaN or infinity): {value}")]
    NonFinitePose {
        /// Which input carried the pose.
        what: &'static str,
        /// The pose, formatted.
        value: String,
    },
    /// A timestamp is NaN, infinite, or earlier than the one before it.
    #[error("{what} timestamp {got} s is not valid: expected a finite time after the previous {previous} s")]
    NonMonotonicStamp {
        /// Which stream the timestamp belongs to.
        what: &'static str,
        /// The previous timestamp of that stream (seconds).
        previous: f64,
        /// The rejected timestamp (seconds).
        got: f64,
    },
    /// An image has no pixels, or its buffer does not match its declared size.
    #[error("invalid image: {reason}")]
    InvalidImage {
        /// What is wrong with it.
        reason: String,
    },
    /// An image has a size other than the one the detector was built for.
    #[error("image is {got_width}×{got_height} but the detector expects {width}×{height}")]
    ImageSizeMismatch {
        /// Width the detector was built for.
        width: u32,
        /// Height the detector was built for.
        height: u32,
        /// Width of the rejected image.
        got_width: u32,
        /// Height of the rejected image.
        got_height: u32,
    },
    /// A tag id outside the tag36h11 family (0–586).
    #[error("tag id {id} is not in tag36h11: expected 0..{count}")]
    UnknownTagId {
        /// The requested id.
        id: u32,
        /// Number of codes in the family.
        count: usize,
    },
    /// The detection library failed.
    #[error("AprilTag detector ({backend}) failed: {reason}")]
    Detector {
        /// Which backend failed.
        backend: &'static str,
        /// The library's message.
        reason: String,
    },
}

/// Returns `value` if it is finite and strictly positive, else an error naming `field`.
pub fn require_positive(field: &'static str, value: f32) -> Result<f32, PerceptionError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(PerceptionError::InvalidParameter {
            field,
            value: value.to_string(),
            expected: "a finite number > 0",
        })
    }
}
