//! Binary checkpoint container: magic, format version, payload length and an FNV-1a 64
//! checksum, then the payload as a sequence of length-prefixed little-endian fields. Written to
//! a temporary file in the same directory and renamed, so a crash never leaves a half-written
//! checkpoint under the final name.

use std::path::Path;

use rand_chacha::ChaCha8Rng;

use crate::adam::Adam;
use crate::error::LearnError;
use crate::linalg::Matrix;

/// File magic.
const MAGIC: &[u8; 8] = b"PHSHLRN\0";
/// Current format version; older or newer versions are rejected with a clear error.
pub const FORMAT_VERSION: u32 = 2;
const HEADER: usize = 8 + 4 + 8 + 8;

/// FNV-1a 64-bit hash (corruption check, not a cryptographic signature).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Appends fields to a payload.
#[derive(Default)]
pub struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    /// A u64.
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// An f32.
    pub fn f32(&mut self, v: f32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// Raw bytes with their length.
    pub fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.buf.extend_from_slice(v);
    }
    /// A UTF-8 string.
    pub fn str(&mut self, v: &str) {
        self.bytes(v.as_bytes());
    }
    /// An f32 slice with its length.
    pub fn f32s(&mut self, v: &[f32]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|x| self.buf.extend_from_slice(&x.to_le_bytes()));
    }
    /// An f64 slice with its length.
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|x| self.buf.extend_from_slice(&x.to_le_bytes()));
    }
    /// A matrix.
    pub fn matrix(&mut self, m: &Matrix) {
        self.u64(m.rows as u64);
        self.u64(m.cols as u64);
        self.f32s(&m.data);
    }
    /// An Adam state.
    pub fn adam(&mut self, a: &Adam) {
        self.f32s(&a.m);
        self.f32s(&a.v);
        self.u64(a.step);
        for v in [a.beta1, a.beta2, a.eps, a.weight_decay] {
            self.f32(v);
        }
    }
    /// A ChaCha8 generator's exact position.
    pub fn rng(&mut self, r: &ChaCha8Rng) {
        self.bytes(&r.get_seed());
        self.u64(r.get_stream());
        self.bytes(&r.get_word_pos().to_le_bytes());
    }

    /// Writes header + payload to `path` atomically (temporary file, then rename).
    pub fn write_atomic(&self, path: &Path) -> Result<(), LearnError> {
        let mut out = Vec::with_capacity(HEADER + self.buf.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(self.buf.len() as u64).to_le_bytes());
        out.extend_from_slice(&fnv1a(&self.buf).to_le_bytes());
        out.extend_from_slice(&self.buf);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| LearnError::io(dir, e))?;
        }
        physhsi_files::write_atomic(path, &out)
            .map_err(|e| LearnError::Checkpoint { path: path.to_path_buf(), message: e.message })
    }
}

/// Reads fields back, in the order they were written, with errors naming the field.
pub struct Reader<'a> {
    path: &'a Path,
    buf: Vec<u8>,
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Opens and verifies a checkpoint (magic, version, length, checksum).
    pub fn open(path: &'a Path) -> Result<Self, LearnError> {
        let bytes = std::fs::read(path).map_err(|e| LearnError::io(path, e))?;
        let err = |m: String| LearnError::Checkpoint { path: path.to_path_buf(), message: m };
        if bytes.len() < HEADER || &bytes[..8] != MAGIC {
            return Err(err("not a physhsi-learn checkpoint (bad magic or shorter than the header)".into()));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(err(format!("format version {version}, this build reads version {FORMAT_VERSION}")));
        }
        let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes")) as usize;
        let sum = u64::from_le_bytes(bytes[20..28].try_into().expect("8 bytes"));
        if bytes.len() - HEADER != len {
            return Err(err(format!(
                "truncated or padded: header announces {len} payload bytes, file has {}",
                bytes.len() - HEADER
            )));
        }
        let buf = bytes[HEADER..].to_vec();
        if fnv1a(&buf) != sum {
            return Err(err("checksum mismatch: the file is corrupted".into()));
        }
        Ok(Self { path, buf, pos: 0 })
    }

    fn err(&self, field: &str, m: &str) -> LearnError {
        LearnError::Checkpoint { path: self.path.to_path_buf(), message: format!("field `{field}`: {m}") }
    }

    fn take(&mut self, n: usize, field: &str) -> Result<&[u8], LearnError> {
        if self.buf.len() - self.pos < n {
            return Err(self.err(field, "payload ends early"));
        }
        self.pos += n;
        Ok(&self.buf[self.pos - n..self.pos])
    }

    /// A u64.
    pub fn u64(&mut self, field: &str) -> Result<u64, LearnError> {
        Ok(u64::from_le_bytes(self.take(8, field)?.try_into().expect("8 bytes")))
    }
    /// An f32.
    pub fn f32(&mut self, field: &str) -> Result<f32, LearnError> {
        Ok(f32::from_le_bytes(self.take(4, field)?.try_into().expect("4 bytes")))
    }
    fn len(&mut self, field: &str, elem: usize) -> Result<usize, LearnError> {
        let n = self.u64(field)? as usize;
        if n.checked_mul(elem).is_none_or(|b| b > self.buf.len() - self.pos) {
            return Err(self.err(field, &format!("length {n} exceeds the remaining payload")));
        }
        Ok(n)
    }
    /// Raw bytes.
    pub fn bytes(&mut self, field: &str) -> Result<Vec<u8>, LearnError> {
        let n = self.len(field, 1)?;
        Ok(self.take(n, field)?.to_vec())
    }
    /// A UTF-8 string.
    pub fn str(&mut self, field: &str) -> Result<String, LearnError> {
        let b = self.bytes(field)?;
        String::from_utf8(b).map_err(|_| self.err(field, "not UTF-8"))
    }
    /// An f32 vector.
    pub fn f32s(&mut self, field: &str) -> Result<Vec<f32>, LearnError> {
        let n = self.len(field, 4)?;
        Ok(self
            .take(n * 4, field)?
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect())
    }
    /// An f64 vector.
    pub fn f64s(&mut self, field: &str) -> Result<Vec<f64>, LearnError> {
        let n = self.len(field, 8)?;
        Ok(self
            .take(n * 8, field)?
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }
    /// A matrix.
    pub fn matrix(&mut self, field: &str) -> Result<Matrix, LearnError> {
        let rows = self.u64(field)? as usize;
        let cols = self.u64(field)? as usize;
        let data = self.f32s(field)?;
        Matrix::from_vec(rows, cols, data, field).map_err(|e| self.err(field, &e.to_string()))
    }
    /// An Adam state of `len` parameters.
    pub fn adam(&mut self, field: &str, len: usize) -> Result<Adam, LearnError> {
        let m = self.f32s(field)?;
        let v = self.f32s(field)?;
        if m.len() != len || v.len() != len {
            return Err(self.err(
                field,
                &format!("optimizer moments for {} parameters, the network has {len}", m.len()),
            ));
        }
        let step = self.u64(field)?;
        let (beta1, beta2, eps, weight_decay) =
            (self.f32(field)?, self.f32(field)?, self.f32(field)?, self.f32(field)?);
        Ok(Adam { m, v, step, beta1, beta2, eps, weight_decay })
    }
    /// A ChaCha8 generator at its saved position.
    pub fn rng(&mut self, field: &str) -> Result<ChaCha8Rng, LearnError> {
        use rand::SeedableRng;
        let seed: [u8; 32] =
            self.bytes(field)?.try_into().map_err(|_| self.err(field, "seed is not 32 bytes"))?;
        let stream = self.u64(field)?;
        let pos: [u8; 16] =
            self.bytes(field)?.try_into().map_err(|_| self.err(field, "position is not 16 bytes"))?;
        let mut r = ChaCha8Rng::from_seed(seed);
        r.set_stream(stream);
        r.set_word_pos(u128::from_le_bytes(pos));
        Ok(r)
    }
    /// Fails unless every byte was read.
    pub fn finish(self) -> Result<(), LearnError> {
        if self.pos != self.buf.len() {
            return Err(self.err("<end>", &format!("{} unread bytes", self.buf.len() - self.pos)));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn fields_round_trip_and_damage_is_reported() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.ckpt");
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let _: u32 = rng.random();
        let mut w = Writer::default();
        w.str("hello");
        w.f32s(&[1.5, -0.0, f32::MIN_POSITIVE]);
        w.rng(&rng);
        w.write_atomic(&path).unwrap();
        let mut r = Reader::open(&path).unwrap();
        assert_eq!(r.str("s").unwrap(), "hello");
        assert_eq!(r.f32s("v").unwrap(), vec![1.5, -0.0, f32::MIN_POSITIVE]);
        let mut back = r.rng("rng").unwrap();
        r.finish().unwrap();
        assert_eq!(back.random::<u64>(), rng.random::<u64>());

        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        assert!(Reader::open(&path).err().unwrap().to_string().contains("truncated"));
        let mut bad = bytes.clone();
        bad[HEADER + 2] ^= 1;
        std::fs::write(&path, &bad).unwrap();
        assert!(Reader::open(&path).err().unwrap().to_string().contains("checksum"));
        std::fs::write(&path, b"garbage").unwrap();
        assert!(Reader::open(&path).err().unwrap().to_string().contains("not a physhsi-learn checkpoint"));
    }
}
