//! Writing output files so that a failed or interrupted write never leaves a half-written file
//! under the final name: every file is written to a temporary file in the destination's folder
//! and renamed onto it only when complete. Bytes go through [`write_atomic`], pictures through
//! [`write_png`], which also registers the embedded plot font. Lines on stdout go through
//! [`say!`], which a closed pipe does not turn into a panic.

mod atomic;
mod png;
pub mod stdout;

pub use atomic::write_atomic;
pub use png::{Canvas, DrawError, write_png};

use std::path::PathBuf;

/// Why a file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {message}", path.display())]
pub struct WriteError {
    /// The destination.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

impl WriteError {
    fn new(path: &std::path::Path, message: impl std::fmt::Display) -> Self {
        Self { path: path.to_path_buf(), message: message.to_string() }
    }
}
