//! Dense, contiguous, row-major tensors rebuilt from torch storages.

/// Element type of a tensor, named after the torch storage class it comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DType {
    /// `FloatStorage`, IEEE f32.
    F32,
    /// `DoubleStorage`, IEEE f64.
    F64,
    /// `HalfStorage`, IEEE f16 (kept as raw bits).
    F16,
    /// `LongStorage`, i64.
    I64,
    /// `IntStorage`, i32.
    I32,
    /// `ShortStorage`, i16.
    I16,
    /// `CharStorage`, i8.
    I8,
    /// `ByteStorage`, u8.
    U8,
    /// `BoolStorage`, one byte per element.
    Bool,
}

impl DType {
    /// Maps a torch storage class name (`FloatStorage`, …) to its dtype.
    pub fn from_storage_class(name: &str) -> Option<Self> {
        Some(match name {
            "FloatStorage" => DType::F32,
            "DoubleStorage" => DType::F64,
            "HalfStorage" => DType::F16,
            "LongStorage" => DType::I64,
            "IntStorage" => DType::I32,
            "ShortStorage" => DType::I16,
            "CharStorage" => DType::I8,
            "ByteStorage" => DType::U8,
            "BoolStorage" => DType::Bool,
            _ => return None,
        })
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            DType::F64 | DType::I64 => 8,
            DType::F32 | DType::I32 => 4,
            DType::F16 | DType::I16 => 2,
            DType::I8 | DType::U8 | DType::Bool => 1,
        }
    }

    /// The numpy dtype string of this type (little-endian), as written in `.npy` headers.
    pub fn npy_descr(self) -> &'static str {
        match self {
            DType::F32 => "<f4",
            DType::F64 => "<f8",
            DType::F16 => "<f2",
            DType::I64 => "<i8",
            DType::I32 => "<i4",
            DType::I16 => "<i2",
            DType::I8 => "|i1",
            DType::U8 => "|u1",
            DType::Bool => "|b1",
        }
    }

    /// The dtype whose `.npy` descriptor is `descr`.
    pub fn from_npy_descr(descr: &str) -> Option<Self> {
        [
            DType::F32,
            DType::F64,
            DType::F16,
            DType::I64,
            DType::I32,
            DType::I16,
            DType::I8,
            DType::U8,
            DType::Bool,
        ]
        .into_iter()
        .find(|d| d.npy_descr() == descr)
    }

    /// torch's name for the dtype (`float32`, …).
    pub fn name(self) -> &'static str {
        match self {
            DType::F32 => "float32",
            DType::F64 => "float64",
            DType::F16 => "float16",
            DType::I64 => "int64",
            DType::I32 => "int32",
            DType::I16 => "int16",
            DType::I8 => "int8",
            DType::U8 => "uint8",
            DType::Bool => "bool",
        }
    }
}

/// A dense tensor: dtype, shape and the contiguous little-endian bytes of its elements in
/// row-major order (views and strides are resolved when the tensor is rebuilt).
#[derive(Debug, Clone, PartialEq)]
pub struct Tensor {
    dtype: DType,
    shape: Vec<usize>,
    bytes: Vec<u8>,
}

/// Why a tensor could not be built from its parts.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("tensor of shape {shape:?} ({dtype}) needs {expected} bytes, got {got}")]
pub struct TensorSizeError {
    shape: Vec<usize>,
    dtype: &'static str,
    expected: usize,
    got: usize,
}

impl Tensor {
    /// Builds a tensor from contiguous little-endian element bytes.
    pub fn from_bytes(dtype: DType, shape: Vec<usize>, bytes: Vec<u8>) -> Result<Self, TensorSizeError> {
        let expected = shape.iter().try_fold(dtype.size(), |acc, &d| acc.checked_mul(d));
        match expected {
            Some(n) if n == bytes.len() => Ok(Self { dtype, shape, bytes }),
            _ => Err(TensorSizeError {
                shape,
                dtype: dtype.name(),
                expected: expected.unwrap_or(usize::MAX),
                got: bytes.len(),
            }),
        }
    }

    /// An f32 tensor with the given shape and values (the length must match the shape).
    pub fn from_f32(shape: Vec<usize>, values: &[f32]) -> Result<Self, TensorSizeError> {
        Self::from_bytes(DType::F32, shape, values.iter().flat_map(|v| v.to_le_bytes()).collect())
    }

    /// The element type.
    pub fn dtype(&self) -> DType {
        self.dtype
    }

    /// The shape (empty for a 0-d tensor).
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// Number of elements.
    pub fn numel(&self) -> usize {
        self.shape.iter().product()
    }

    /// The raw little-endian element bytes, row-major.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// The elements as f32 if the dtype is F32 (bit-exact).
    pub fn as_f32_vec(&self) -> Option<Vec<f32>> {
        (self.dtype == DType::F32).then(|| {
            self.bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
        })
    }

    /// The elements as f64 if the dtype is F64 (bit-exact).
    pub fn as_f64_vec(&self) -> Option<Vec<f64>> {
        (self.dtype == DType::F64).then(|| self.bytes.chunks_exact(8).map(le_f64).collect())
    }

    /// The elements of any floating or integer dtype converted to f64 (`None` for f16).
    pub fn to_f64_vec(&self) -> Option<Vec<f64>> {
        let b = &self.bytes;
        Some(match self.dtype {
            DType::F32 => {
                b.chunks_exact(4).map(|c| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]]))).collect()
            }
            DType::F64 => b.chunks_exact(8).map(le_f64).collect(),
            DType::F16 => return None,
            _ => self.to_i64_vec()?.into_iter().map(|v| v as f64).collect(),
        })
    }

    /// The elements of an integer or bool dtype as i64.
    pub fn to_i64_vec(&self) -> Option<Vec<i64>> {
        let b = &self.bytes;
        Some(match self.dtype {
            DType::I64 => b.chunks_exact(8).map(|c| le_f64_bits(c) as i64).collect(),
            DType::I32 => {
                b.chunks_exact(4).map(|c| i64::from(i32::from_le_bytes([c[0], c[1], c[2], c[3]]))).collect()
            }
            DType::I16 => b.chunks_exact(2).map(|c| i64::from(i16::from_le_bytes([c[0], c[1]]))).collect(),
            DType::I8 => b.iter().map(|&x| i64::from(x as i8)).collect(),
            DType::U8 | DType::Bool => b.iter().map(|&x| i64::from(x)).collect(),
            DType::F32 | DType::F64 | DType::F16 => return None,
        })
    }

    /// The elements as f32: exact for F32, rounded for F64 and integers (`None` for f16).
    pub fn to_f32_vec(&self) -> Option<Vec<f32>> {
        match self.dtype {
            DType::F32 => self.as_f32_vec(),
            _ => Some(self.to_f64_vec()?.into_iter().map(|v| v as f32).collect()),
        }
    }
}

fn le_f64_bits(c: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(c);
    u64::from_le_bytes(a)
}

fn le_f64(c: &[u8]) -> f64 {
    f64::from_bits(le_f64_bits(c))
}
