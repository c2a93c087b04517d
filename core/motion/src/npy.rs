//! `.npy` arrays and `.npz` archives (a stored zip of `.npy` entries), written and read exactly
//! (same dtype, shape and bytes), so numpy users read what the importer read.

use std::io::{Read, Seek, Write};
use std::path::Path;

use crate::pt::{DType, Tensor};

/// Why an `.npy`/`.npz` could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum NpyError {
    /// File-system error.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The zip container could not be written or read.
    #[error("{path}: zip: {reason}")]
    Zip {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// An `.npy` entry is malformed or uses an unsupported dtype/order.
    #[error("{path}: entry {entry}: {reason}")]
    Format {
        /// The file.
        path: String,
        /// The entry name.
        entry: String,
        /// What was expected.
        reason: String,
    },
}

/// Encodes one tensor as `.npy` (format 1.0, C order, little-endian).
pub fn encode_npy(t: &Tensor) -> Vec<u8> {
    let shape = match t.shape() {
        [] => "()".to_owned(),
        [n] => format!("({n},)"),
        dims => format!("({})", dims.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    };
    let mut header =
        format!("{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}", t.dtype().npy_descr());
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + t.bytes().len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(t.bytes());
    out
}

/// Decodes an `.npy` byte string written by numpy or [`encode_npy`] (C order, little-endian or
/// byte-sized dtypes).
pub fn decode_npy(bytes: &[u8]) -> Result<Tensor, String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("missing the \\x93NUMPY magic".into());
    }
    let (hlen, start) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10usize),
        2 | 3 if bytes.len() >= 12 => {
            (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12)
        }
        v => return Err(format!("unsupported .npy version {v}")),
    };
    let end = start.checked_add(hlen).filter(|&e| e <= bytes.len()).ok_or("truncated header")?;
    let header = std::str::from_utf8(&bytes[start..end]).map_err(|_| "header is not UTF-8")?;
    let field = |key: &str| -> Result<&str, String> {
        let at = header.find(&format!("'{key}':")).ok_or(format!("header lacks '{key}'"))?;
        Ok(header[at + key.len() + 3..].trim_start())
    };
    let descr = field("descr")?;
    let descr = descr.strip_prefix('\'').and_then(|d| d.split('\'').next()).ok_or("bad 'descr'")?;
    let dtype = DType::from_npy_descr(descr).ok_or(format!("unsupported dtype {descr}"))?;
    if !field("fortran_order")?.starts_with("False") {
        return Err("Fortran-order arrays are not supported".into());
    }
    let shape_txt = field("shape")?;
    let shape_txt = shape_txt.strip_prefix('(').and_then(|s| s.split(')').next()).ok_or("bad 'shape'")?;
    let shape = shape_txt
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| format!("bad shape entry {s:?}")))
        .collect::<Result<Vec<_>, _>>()?;
    Tensor::from_bytes(dtype, shape, bytes[end..].to_vec()).map_err(|e| e.to_string())
}

/// Writes `arrays` as an `.npz` (stored entries `<name>.npy`) plus optional extra raw entries,
/// atomically: to a temporary file next to `path`, then renamed.
pub fn write_npz(
    path: &Path,
    arrays: &[(String, Tensor)],
    extra_files: &[(String, Vec<u8>)],
) -> Result<(), NpyError> {
    let p = path.display().to_string();
    let tmp = path.with_extension("npz.tmp");
    let io = |source| NpyError::Io { path: p.clone(), source };
    let zip_err = |e: zip::result::ZipError| NpyError::Zip { path: p.clone(), reason: e.to_string() };
    let file = std::fs::File::create(&tmp).map_err(io)?;
    let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(file));
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .large_file(false);
    for (name, bytes) in extra_files {
        zip.start_file(name.as_str(), opts).map_err(zip_err)?;
        zip.write_all(bytes).map_err(io)?;
    }
    for (name, t) in arrays {
        zip.start_file(format!("{name}.npy"), opts).map_err(zip_err)?;
        zip.write_all(&encode_npy(t)).map_err(io)?;
    }
    let mut inner = zip.finish().map_err(zip_err)?;
    inner.flush().map_err(io)?;
    drop(inner);
    std::fs::rename(&tmp, path).map_err(io)
}

/// The content of an `.npz`: its `.npy` arrays (names without the suffix) and its other entries.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Npz {
    /// `(name, array)` in archive order.
    pub arrays: Vec<(String, Tensor)>,
    /// Entries that are not `.npy` arrays, `(name, bytes)`.
    pub files: Vec<(String, Vec<u8>)>,
}

impl Npz {
    /// The array called `name`.
    pub fn array(&self, name: &str) -> Option<&Tensor> {
        self.arrays.iter().find(|(n, _)| n == name).map(|(_, t)| t)
    }

    /// The raw entry called `name`.
    pub fn file(&self, name: &str) -> Option<&[u8]> {
        self.files.iter().find(|(n, _)| n == name).map(|(_, b)| b.as_slice())
    }
}

/// Reads an `.npz` archive (stored entries only), refusing entries above `max_entry_bytes`.
pub fn read_npz(path: &Path, max_entry_bytes: u64) -> Result<Npz, NpyError> {
    let p = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|source| NpyError::Io { path: p.clone(), source })?;
    read_npz_from(&p, std::io::BufReader::new(file), max_entry_bytes)
}

fn read_npz_from<R: Read + Seek>(p: &str, reader: R, max: u64) -> Result<Npz, NpyError> {
    let zip_err = |e: zip::result::ZipError| NpyError::Zip { path: p.to_owned(), reason: e.to_string() };
    let mut zip = zip::ZipArchive::new(reader).map_err(zip_err)?;
    let mut out = Npz::default();
    for i in 0..zip.len() {
        let entry = zip.by_index(i).map_err(zip_err)?;
        let name = entry.name().map_err(zip_err)?.into_owned();
        let fmt = |reason: String| NpyError::Format { path: p.to_owned(), entry: name.clone(), reason };
        if entry.size() > max {
            return Err(fmt(format!("{} bytes, more than the limit of {max}", entry.size())));
        }
        let mut bytes = Vec::new();
        entry.take(max + 1).read_to_end(&mut bytes).map_err(|e| fmt(e.to_string()))?;
        match name.strip_suffix(".npy") {
            Some(stem) => {
                let t = decode_npy(&bytes).map_err(fmt)?;
                out.arrays.push((stem.to_owned(), t));
            }
            None => out.files.push((name, bytes)),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_round_trip_keeps_dtype_shape_and_bits() {
        let v = [1.5f32, -0.0, f32::MIN_POSITIVE, 3.25e7, 7.0, -2.0];
        let t = Tensor::from_f32(vec![2, 3], &v).expect("shape fits");
        let bytes = encode_npy(&t);
        assert_eq!((bytes.len() - t.bytes().len()) % 64, 0, "header is padded to 64 bytes");
        let back = decode_npy(&bytes).expect("decodes");
        assert_eq!(back, t);
        let scalar = Tensor::from_bytes(DType::I64, vec![], 42i64.to_le_bytes().to_vec()).expect("0-d");
        assert_eq!(decode_npy(&encode_npy(&scalar)).expect("0-d decodes"), scalar);
    }

    #[test]
    fn npy_rejects_truncated_data() {
        let t = Tensor::from_f32(vec![4], &[1.0, 2.0, 3.0, 4.0]).expect("shape fits");
        let bytes = encode_npy(&t);
        let err = decode_npy(&bytes[..bytes.len() - 1]).unwrap_err();
        assert!(err.contains("needs 16 bytes, got 15"), "{err}");
    }

    #[test]
    fn npz_round_trip() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("a.npz");
        let a = Tensor::from_f32(vec![3], &[1.0, 2.0, 3.0]).expect("fits");
        let b = Tensor::from_bytes(DType::F64, vec![1, 1], 2.5f64.to_le_bytes().to_vec()).expect("fits");
        write_npz(
            &path,
            &[("a".into(), a.clone()), ("b".into(), b.clone())],
            &[("meta.json".into(), b"{}".to_vec())],
        )
        .expect("writes");
        let npz = read_npz(&path, 1 << 20).expect("reads");
        assert_eq!(npz.array("a"), Some(&a));
        assert_eq!(npz.array("b"), Some(&b));
        assert_eq!(npz.file("meta.json"), Some(&b"{}"[..]));
    }
}
