//! Reading torch `.pt` files (the zip format of `torch.save` since torch 1.6) without Python.
//!
//! A file is a stored (uncompressed) zip archive with `<prefix>/data.pkl` (a pickle of the saved
//! object), one `<prefix>/data/<key>` entry per storage holding its raw little-endian elements,
//! and small metadata entries (`byteorder`, `version`). [`read_pt`] runs the pickle with the
//! bounded machine of [`pickle`], loading storages on demand, and returns the top-level dict with
//! every key kept in file order.

pub mod pickle;
pub mod tensor;
pub mod value;

use std::io::Read;
use std::path::{Path, PathBuf};

pub use pickle::{Limits, PickleError};
pub use tensor::{DType, Tensor};
pub use value::PyValue;

/// Why a `.pt` file could not be read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum PtError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The zip container is malformed or not what torch writes.
    #[error("{path}: not a torch zip archive: {reason}")]
    Archive {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The pickle inside is malformed, hostile or uses unsupported features.
    #[error("{path}: {source}")]
    Pickle {
        /// The file.
        path: PathBuf,
        /// The decoding error.
        source: PickleError,
    },
    /// The pickle decoded, but its top level is not a dict with string keys.
    #[error("{path}: top-level object is {found}, expected a dict with string keys")]
    NotADict {
        /// The file.
        path: PathBuf,
        /// What was found instead.
        found: String,
    },
}

/// The decoded content of one `.pt` file: its top-level dict, keys in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct PtArchive {
    /// The file it was read from.
    pub path: PathBuf,
    /// `(key, value)` pairs of the top-level dict, in file order.
    pub entries: Vec<(String, PyValue)>,
}

impl PtArchive {
    /// The value stored under `key`.
    pub fn get(&self, key: &str) -> Option<&PyValue> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    /// The tensor stored under `key`, if that key holds a tensor.
    pub fn tensor(&self, key: &str) -> Option<&Tensor> {
        match self.get(key) {
            Some(PyValue::Tensor(t)) => Some(t),
            _ => None,
        }
    }
}

/// Reads a `.pt` file with the default [`Limits`].
pub fn read_pt(path: &Path) -> Result<PtArchive, PtError> {
    let bytes = std::fs::read(path).map_err(|source| PtError::Io { path: path.to_path_buf(), source })?;
    read_pt_bytes(path, &bytes, &Limits::default())
}

/// Decodes the bytes of a `.pt` file; `path` is used in error messages only.
pub fn read_pt_bytes(path: &Path, bytes: &[u8], limits: &Limits) -> Result<PtArchive, PtError> {
    let archive_err = |reason: String| PtError::Archive { path: path.to_path_buf(), reason };
    if bytes.starts_with(&[0x80]) {
        return Err(archive_err(
            "this is a legacy (pre-1.6) torch pickle; re-save it with torch.save(..., _use_new_zipfile_serialization=True)"
                .into(),
        ));
    }
    let mut zip =
        zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| archive_err(e.to_string()))?;
    if zip.len() > limits.max_entries {
        return Err(archive_err(format!(
            "{} entries, more than the limit of {}",
            zip.len(),
            limits.max_entries
        )));
    }
    let names: Vec<String> = zip
        .file_names()
        .map(|n| n.map(|n| n.into_owned()))
        .collect::<Result<_, _>>()
        .map_err(|e| archive_err(e.to_string()))?;
    let Some(pkl) = names.iter().find(|n| *n == "data.pkl" || n.ends_with("/data.pkl")).cloned() else {
        return Err(archive_err("no data.pkl entry".into()));
    };
    let prefix = pkl.strip_suffix("data.pkl").unwrap_or_default().to_owned();
    if let Some(order) = names.iter().find(|n| **n == format!("{prefix}byteorder")).cloned() {
        let order = read_entry(&mut zip, &order, 64).map_err(archive_err)?;
        if order != b"little" {
            return Err(archive_err(format!(
                "byte order {:?} is not supported (expected \"little\")",
                String::from_utf8_lossy(&order)
            )));
        }
    }
    let pickle_bytes = read_entry(&mut zip, &pkl, limits.max_pickle_bytes).map_err(archive_err)?;
    let mut load = |key: &str, dtype: DType, numel: usize| -> Result<Tensor, String> {
        let name = format!("{prefix}data/{key}");
        let expected = numel.checked_mul(dtype.size()).ok_or("size overflows")?;
        let data = read_entry(&mut zip, &name, limits.max_storage_bytes)?;
        if data.len() < expected {
            return Err(format!(
                "entry {name} has {} bytes, {numel} {} elements need {expected}",
                data.len(),
                dtype.name()
            ));
        }
        let mut data = data;
        data.truncate(expected);
        Tensor::from_bytes(dtype, vec![numel], data).map_err(|e| e.to_string())
    };
    let value = pickle::unpickle(&pickle_bytes, limits, &mut load)
        .map_err(|source| PtError::Pickle { path: path.to_path_buf(), source })?;
    let not_a_dict = |found: String| PtError::NotADict { path: path.to_path_buf(), found };
    let PyValue::Dict(items) = value else {
        return Err(not_a_dict(format!("a {}", value.kind())));
    };
    let entries = items
        .into_iter()
        .map(|(k, v)| match k {
            PyValue::Str(k) => Ok((k, v)),
            other => Err(not_a_dict(format!("a dict with a {} key", other.kind()))),
        })
        .collect::<Result<_, _>>()?;
    Ok(PtArchive { path: path.to_path_buf(), entries })
}

/// Reads one zip entry completely, refusing entries larger than `max` bytes.
fn read_entry<R: Read + std::io::Seek>(
    zip: &mut zip::ZipArchive<R>,
    name: &str,
    max: u64,
) -> Result<Vec<u8>, String> {
    let entry = zip.by_name(name).map_err(|e| format!("entry {name}: {e}"))?;
    if entry.size() > max {
        return Err(format!("entry {name} declares {} bytes, more than the limit of {max}", entry.size()));
    }
    let mut out = Vec::with_capacity(entry.size() as usize);
    entry.take(max + 1).read_to_end(&mut out).map_err(|e| format!("entry {name}: {e}"))?;
    if out.len() as u64 > max {
        return Err(format!("entry {name} is larger than the limit of {max} bytes"));
    }
    Ok(out)
}
