//! `.pt` → `.npz` export: every tensor under its key with its dtype and shape, unchanged bytes;
//! Python scalars as 0-d arrays the way `numpy.asarray` would type them (int → int64,
//! float → float64, bool → bool), numeric lists as 1-D float64. Other values (strings, nested
//! containers) have no array form and are reported as skipped.

use std::path::Path;

use crate::npy::{NpyError, write_npz};
use crate::pt::{DType, PtArchive, PyValue, Tensor};

/// What an export wrote and what it skipped.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExportReport {
    /// `(key, dtype, shape)` of every written array.
    pub written: Vec<(String, &'static str, Vec<usize>)>,
    /// `(key, kind)` of every value with no array form.
    pub skipped: Vec<(String, &'static str)>,
}

/// The array form of a decoded value, if it has one.
pub fn as_array(v: &PyValue) -> Option<Tensor> {
    let scalar = |d: DType, b: Vec<u8>| Tensor::from_bytes(d, vec![], b).ok();
    match v {
        PyValue::Tensor(t) => Some(t.clone()),
        PyValue::Int(i) => scalar(DType::I64, i.to_le_bytes().to_vec()),
        PyValue::Float(f) => scalar(DType::F64, f.to_le_bytes().to_vec()),
        PyValue::Bool(b) => scalar(DType::Bool, vec![u8::from(*b)]),
        PyValue::List(items) | PyValue::Tuple(items) => {
            let nums: Option<Vec<f64>> = items
                .iter()
                .map(|x| match x {
                    PyValue::Int(_) | PyValue::Float(_) => x.as_f64(),
                    _ => None,
                })
                .collect();
            let nums = nums?;
            Tensor::from_bytes(
                DType::F64,
                vec![nums.len()],
                nums.iter().flat_map(|x| x.to_le_bytes()).collect(),
            )
            .ok()
        }
        _ => None,
    }
}

/// Writes the archive's values as an `.npz` at `out` (atomically).
pub fn export_npz(archive: &PtArchive, out: &Path) -> Result<ExportReport, NpyError> {
    let mut report = ExportReport::default();
    let mut arrays = Vec::new();
    for (k, v) in &archive.entries {
        match as_array(v) {
            Some(t) => {
                report.written.push((k.clone(), t.dtype().name(), t.shape().to_vec()));
                arrays.push((k.clone(), t));
            }
            None => report.skipped.push((k.clone(), v.kind())),
        }
    }
    write_npz(out, &arrays, &[])?;
    Ok(report)
}
