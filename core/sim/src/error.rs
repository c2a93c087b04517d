//! Errors of the simulator: bad model files, bad configuration values, bad state writes.

use std::path::PathBuf;

/// Everything that can go wrong when loading the G1, configuring a world or writing its state.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The shared data folder or one of its files is missing.
    #[error(transparent)]
    Assets(#[from] physhsi_assets::AssetsError),
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The URDF could not be parsed or does not describe the 29-DoF G1 this crate expects.
    #[error("URDF {path}: {message}")]
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// What is wrong, naming the link or joint.
        message: String,
    },
    /// `joint_id.txt` is malformed or disagrees with the URDF.
    #[error("joint order file {path}: {message}")]
    JointOrder {
        /// The joint-order file.
        path: PathBuf,
        /// What is wrong, naming the line and joint.
        message: String,
    },
    /// A configuration value is out of its valid range.
    #[error("invalid config value {field} = {value}: expected {expected}")]
    Config {
        /// The dotted key, e.g. `sim.dt`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What would have been accepted.
        expected: String,
    },
    /// A TOML config could not be parsed.
    #[error("cannot parse sim config: {0}")]
    Toml(#[from] toml::de::Error),
    /// A state or parameter passed to a world is unusable (non-finite, wrong length, unknown id).
    #[error("invalid {what}: {message}")]
    InvalidInput {
        /// Which argument, e.g. `RobotStateWrite.q`.
        what: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// Rendering the collision-model picture failed.
    #[error("drawing {path}: {message}")]
    Plot {
        /// The PNG being written.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
}

/// Result alias of this crate.
pub type Result<T, E = SimError> = std::result::Result<T, E>;

impl SimError {
    /// Shorthand for a [`SimError::Config`] error.
    pub(crate) fn config(field: &str, value: impl ToString, expected: &str) -> Self {
        SimError::Config {
            field: field.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    /// Shorthand for a [`SimError::InvalidInput`] error.
    pub(crate) fn input(what: &'static str, message: impl Into<String>) -> Self {
        SimError::InvalidInput { what, message: message.into() }
    }
}
