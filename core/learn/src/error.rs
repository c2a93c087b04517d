//! The crate's error type: every message names the file, field or value at fault and what was
//! expected.

use std::path::PathBuf;

/// Errors of the learning core.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// A batch or parameter vector has the wrong size.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// What was being checked (e.g. "actor observations from VecEnv::step").
        what: String,
        /// What was expected.
        expected: String,
        /// What was found.
        got: String,
    },
    /// A configuration value is out of range or inconsistent.
    #[error("config field `{field}` = {value}: {expected}")]
    Config {
        /// Dotted field name, e.g. `ppo.minibatches`.
        field: String,
        /// The offending value.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// A TOML configuration could not be parsed.
    #[error("config {source_name}: {message}")]
    ConfigParse {
        /// File name or "<string>".
        source_name: String,
        /// The parser's message (it names line and key).
        message: String,
    },
    /// An environment reported an error.
    #[error("environment: {0}")]
    Env(String),
    /// A checkpoint is unreadable, truncated, corrupted or from another version.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl LearnError {
    /// Shorthand for a [`LearnError::Config`].
    pub fn config(field: &str, value: impl std::fmt::Display, expected: &str) -> Self {
        Self::Config { field: field.to_string(), value: value.to_string(), expected: expected.to_string() }
    }

    /// Shorthand for a [`LearnError::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), source }
    }
}
