//! The Python object tree a torch pickle decodes to, with tensors already materialised.

use super::tensor::Tensor;

/// A decoded Python value. Only the kinds that `torch.save` files of plain data contain are
/// represented; anything else the pickle builds from an unknown global is kept as
/// [`PyValue::Object`] so that nothing is silently dropped.
#[derive(Debug, Clone, PartialEq)]
pub enum PyValue {
    /// `None`.
    None,
    /// `True` / `False`.
    Bool(bool),
    /// A Python int that fits in 64 bits.
    Int(i64),
    /// A Python float (always f64 in pickles).
    Float(f64),
    /// A `str`.
    Str(String),
    /// A `bytes` object.
    Bytes(Vec<u8>),
    /// A `list`.
    List(Vec<PyValue>),
    /// A `tuple`.
    Tuple(Vec<PyValue>),
    /// A `dict` (or `OrderedDict`), in insertion order.
    Dict(Vec<(PyValue, PyValue)>),
    /// A tensor rebuilt from its storage.
    Tensor(Tensor),
    /// A reference to a global (`module.name`) that was never called.
    Global {
        /// The module path.
        module: String,
        /// The attribute name.
        name: String,
    },
    /// The result of calling a global the reader does not interpret, kept verbatim.
    Object {
        /// `module.name` of the callable.
        callable: String,
        /// The call arguments.
        args: Vec<PyValue>,
        /// The state a `BUILD` opcode gave the object, if any.
        state: Option<Box<PyValue>>,
    },
}

impl PyValue {
    /// A short name of the value's kind, for error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            PyValue::None => "None",
            PyValue::Bool(_) => "bool",
            PyValue::Int(_) => "int",
            PyValue::Float(_) => "float",
            PyValue::Str(_) => "str",
            PyValue::Bytes(_) => "bytes",
            PyValue::List(_) => "list",
            PyValue::Tuple(_) => "tuple",
            PyValue::Dict(_) => "dict",
            PyValue::Tensor(_) => "tensor",
            PyValue::Global { .. } => "global",
            PyValue::Object { .. } => "object",
        }
    }

    /// The value as an f64 if it is a Python number (int, float or bool).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            PyValue::Int(i) => Some(*i as f64),
            PyValue::Float(f) => Some(*f),
            PyValue::Bool(b) => Some(f64::from(u8::from(*b))),
            _ => None,
        }
    }

    /// The value as an i64 if it is a Python int (or a one-element integer tensor).
    pub fn as_i64(&self) -> Option<i64> {
        match self {
            PyValue::Int(i) => Some(*i),
            PyValue::Tensor(t) if t.numel() == 1 => t.to_i64_vec().and_then(|v| v.first().copied()),
            _ => None,
        }
    }

    /// A JSON rendering of a non-tensor value (tensors become a `{"tensor": [dtype, shape]}`
    /// description); used to keep unknown scalar keys in the canonical format.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::Value as J;
        match self {
            PyValue::None => J::Null,
            PyValue::Bool(b) => J::Bool(*b),
            PyValue::Int(i) => J::from(*i),
            PyValue::Float(f) => serde_json::Number::from_f64(*f).map_or(J::Null, J::Number),
            PyValue::Str(s) => J::String(s.clone()),
            PyValue::Bytes(b) => J::Array(b.iter().map(|x| J::from(*x)).collect()),
            PyValue::List(v) | PyValue::Tuple(v) => J::Array(v.iter().map(PyValue::to_json).collect()),
            PyValue::Dict(items) => J::Object(
                items
                    .iter()
                    .map(|(k, v)| {
                        let key = match k {
                            PyValue::Str(s) => s.clone(),
                            other => other.to_json().to_string(),
                        };
                        (key, v.to_json())
                    })
                    .collect(),
            ),
            PyValue::Tensor(t) => serde_json::json!({"tensor": [t.dtype().name(), t.shape()]}),
            PyValue::Global { module, name } => serde_json::json!({"global": format!("{module}.{name}")}),
            PyValue::Object { callable, args, state } => serde_json::json!({
                "object": callable,
                "args": args.iter().map(PyValue::to_json).collect::<Vec<_>>(),
                "state": state.as_ref().map(|s| s.to_json()),
            }),
        }
    }
}
