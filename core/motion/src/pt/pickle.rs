//! A pickle opcode machine sufficient for `torch.save` files (protocols 2–5), with hard bounds
//! on memory, nesting and work so that hostile input fails with an error instead of a crash.
//!
//! Values are copied (not shared) when fetched from the memo, as torch's plain-data pickles never
//! rely on aliasing; every copy is charged to a budget so that memo amplification cannot exhaust
//! memory. Tensors are rebuilt (`torch._utils._rebuild_tensor_v2`) into dense row-major data
//! while the pickle runs, from storages the caller loads on demand.

use std::collections::HashMap;

use super::tensor::{DType, Tensor};
use super::value::PyValue;

/// Resource bounds for reading one archive. The defaults accept every released file with a wide
/// margin (the largest pickle is ~4 KiB, the largest storage ~170 KiB).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest accepted `data.pkl`, in bytes.
    pub max_pickle_bytes: u64,
    /// Largest accepted single storage entry, in bytes.
    pub max_storage_bytes: u64,
    /// Total bytes of tensor data and value copies one file may materialise.
    pub max_total_bytes: u64,
    /// Deepest accepted nesting of lists, tuples and dicts.
    pub max_depth: u32,
    /// Largest accepted memo index count.
    pub max_memo: usize,
    /// Largest accepted number of zip entries.
    pub max_entries: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_pickle_bytes: 64 << 20,
            max_storage_bytes: 1 << 30,
            max_total_bytes: 2 << 30,
            max_depth: 64,
            max_memo: 1 << 20,
            max_entries: 1 << 16,
        }
    }
}

/// Why a pickle stream could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("pickle byte {pos}: {reason}")]
pub struct PickleError {
    /// Offset of the failing opcode in the stream.
    pub pos: usize,
    /// What went wrong.
    pub reason: String,
}

/// Loads the storage named by a persistent id: `(key, dtype, numel)` → a 1-D tensor.
pub type StorageLoader<'a> = dyn FnMut(&str, DType, usize) -> Result<Tensor, String> + 'a;

/// A value on the machine's stack with its nesting depth and its cost (value nodes plus tensor
/// bytes / 8), so copies and nesting can be bounded in O(1) per operation.
#[derive(Debug, Clone)]
struct Item {
    value: PyValue,
    depth: u32,
    cost: u64,
}

impl Item {
    fn leaf(value: PyValue) -> Self {
        let cost = match &value {
            PyValue::Tensor(t) => 1 + t.bytes().len() as u64 / 8,
            PyValue::Str(s) => 1 + s.len() as u64 / 8,
            PyValue::Bytes(b) => 1 + b.len() as u64 / 8,
            _ => 1,
        };
        Self { value, depth: 0, cost }
    }
}

enum Slot {
    Mark,
    Item(Item),
}

struct Machine<'d, 'l, 'f> {
    data: &'d [u8],
    pos: usize,
    op_pos: usize,
    stack: Vec<Slot>,
    memo: HashMap<u32, Item>,
    limits: Limits,
    spent: u64,
    load: &'l mut StorageLoader<'f>,
}

/// Runs the pickle in `data` and returns the value it stops with.
pub fn unpickle(data: &[u8], limits: &Limits, load: &mut StorageLoader<'_>) -> Result<PyValue, PickleError> {
    let mut m = Machine {
        data,
        pos: 0,
        op_pos: 0,
        stack: Vec::new(),
        memo: HashMap::new(),
        limits: *limits,
        spent: 0,
        load,
    };
    m.run()
}

impl Machine<'_, '_, '_> {
    fn err<T>(&self, reason: impl Into<String>) -> Result<T, PickleError> {
        Err(PickleError { pos: self.op_pos, reason: reason.into() })
    }

    fn take(&mut self, n: usize) -> Result<&[u8], PickleError> {
        match self.pos.checked_add(n) {
            Some(end) if end <= self.data.len() => {
                let s = &self.data[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            _ => self
                .err(format!("truncated: needs {n} more bytes, stream has {}", self.data.len() - self.pos)),
        }
    }

    fn u8(&mut self) -> Result<u8, PickleError> {
        Ok(self.take(1)?[0])
    }

    fn le_uint(&mut self, n: usize) -> Result<u64, PickleError> {
        let b = self.take(n)?;
        Ok(b.iter().rev().fold(0u64, |acc, &x| (acc << 8) | u64::from(x)))
    }

    fn line(&mut self) -> Result<String, PickleError> {
        let rest = &self.data[self.pos..];
        match rest.iter().position(|&b| b == b'\n') {
            Some(i) => {
                let s = String::from_utf8_lossy(&rest[..i]).into_owned();
                self.pos += i + 1;
                Ok(s)
            }
            None => self.err("truncated: text argument without a newline"),
        }
    }

    fn charge(&mut self, cost: u64) -> Result<(), PickleError> {
        self.spent = self.spent.saturating_add(cost.saturating_mul(8));
        if self.spent > self.limits.max_total_bytes {
            return self.err(format!("exceeds the memory budget of {} bytes", self.limits.max_total_bytes));
        }
        Ok(())
    }

    fn push(&mut self, item: Item) -> Result<(), PickleError> {
        if item.depth > self.limits.max_depth {
            return self.err(format!("nesting deeper than {}", self.limits.max_depth));
        }
        self.stack.push(Slot::Item(item));
        Ok(())
    }

    fn push_leaf(&mut self, value: PyValue) -> Result<(), PickleError> {
        let item = Item::leaf(value);
        self.charge(item.cost)?;
        self.push(item)
    }

    fn pop(&mut self) -> Result<Item, PickleError> {
        match self.stack.pop() {
            Some(Slot::Item(i)) => Ok(i),
            Some(Slot::Mark) => self.err("expected a value, found a mark"),
            None => self.err("stack underflow"),
        }
    }

    fn top_mut(&mut self) -> Result<&mut Item, PickleError> {
        match self.stack.last_mut() {
            Some(Slot::Item(i)) => Ok(i),
            _ => Err(PickleError { pos: self.op_pos, reason: "expected a value on the stack".into() }),
        }
    }

    fn pop_mark(&mut self) -> Result<Vec<Item>, PickleError> {
        let Some(m) = self.stack.iter().rposition(|s| matches!(s, Slot::Mark)) else {
            return self.err("no mark on the stack");
        };
        let items = self
            .stack
            .drain(m..)
            .skip(1)
            .filter_map(|s| match s {
                Slot::Item(i) => Some(i),
                Slot::Mark => None,
            })
            .collect();
        Ok(items)
    }

    /// Pops the items above the last mark while keeping the (just pushed) top value in place.
    fn pop_mark_below_top(&mut self) -> Result<Vec<Item>, PickleError> {
        let top = self.pop()?;
        let items = self.pop_mark()?;
        self.push(top)?;
        Ok(items)
    }

    fn container(items: Vec<Item>, build: impl FnOnce(Vec<PyValue>) -> PyValue) -> Item {
        let depth = 1 + items.iter().map(|i| i.depth).max().unwrap_or(0);
        let cost = 1 + items.iter().map(|i| i.cost).sum::<u64>();
        Item { value: build(items.into_iter().map(|i| i.value).collect()), depth, cost }
    }

    fn extend_top(&mut self, items: Vec<Item>, as_pairs: bool) -> Result<(), PickleError> {
        if as_pairs && !items.len().is_multiple_of(2) {
            return self.err("odd number of items for a dict");
        }
        let max_depth = self.limits.max_depth;
        let pos = self.op_pos;
        let top = self.top_mut()?;
        for i in &items {
            top.depth = top.depth.max(i.depth + 1);
            top.cost += i.cost;
        }
        if top.depth > max_depth {
            return Err(PickleError { pos, reason: format!("nesting deeper than {max_depth}") });
        }
        let mut values = items.into_iter().map(|i| i.value);
        match &mut top.value {
            PyValue::Dict(d) if as_pairs => {
                while let (Some(k), Some(v)) = (values.next(), values.next()) {
                    d.push((k, v));
                }
            }
            PyValue::List(l) if !as_pairs => l.extend(values),
            other => {
                let kind = other.kind();
                return Err(PickleError { pos, reason: format!("cannot add items to a {kind}") });
            }
        }
        Ok(())
    }

    fn memo_put(&mut self, idx: u32) -> Result<(), PickleError> {
        if self.memo.len() >= self.limits.max_memo && !self.memo.contains_key(&idx) {
            return self.err(format!("more than {} memo entries", self.limits.max_memo));
        }
        let item = self.top_mut()?.clone();
        self.charge(item.cost)?;
        self.memo.insert(idx, item);
        Ok(())
    }

    fn memo_get(&mut self, idx: u32) -> Result<(), PickleError> {
        let Some(item) = self.memo.get(&idx).cloned() else {
            return self.err(format!("memo index {idx} was never stored"));
        };
        self.charge(item.cost)?;
        self.push(item)
    }

    fn run(&mut self) -> Result<PyValue, PickleError> {
        loop {
            self.op_pos = self.pos;
            let op = self.u8()?;
            match op {
                0x80 => {
                    let proto = self.u8()?;
                    if proto > 5 {
                        return self.err(format!("unsupported pickle protocol {proto} (expected 2–5)"));
                    }
                }
                0x95 => {
                    self.take(8)?;
                }
                b'.' => {
                    let top = self.pop()?;
                    return Ok(top.value);
                }
                b'(' => self.stack.push(Slot::Mark),
                b'0' => {
                    self.pop()?;
                }
                b'1' => {
                    self.pop_mark()?;
                }
                b'2' => {
                    let top = self.top_mut()?.clone();
                    self.charge(top.cost)?;
                    self.push(top)?;
                }
                b'}' => self.push_leaf(PyValue::Dict(Vec::new()))?,
                b']' | 0x8f => self.push_leaf(PyValue::List(Vec::new()))?,
                b')' => self.push_leaf(PyValue::Tuple(Vec::new()))?,
                b'd' => {
                    self.push_leaf(PyValue::Dict(Vec::new()))?;
                    let items = self.pop_mark_below_top()?;
                    self.extend_top(items, true)?;
                }
                b'l' | 0x91 => {
                    let items = self.pop_mark()?;
                    self.push(Self::container(items, PyValue::List))?;
                }
                b't' => {
                    let items = self.pop_mark()?;
                    self.push(Self::container(items, PyValue::Tuple))?;
                }
                0x85..=0x87 => {
                    let n = usize::from(op - 0x84);
                    let mut items = Vec::with_capacity(n);
                    for _ in 0..n {
                        items.push(self.pop()?);
                    }
                    items.reverse();
                    self.push(Self::container(items, PyValue::Tuple))?;
                }
                b'a' => {
                    let v = self.pop()?;
                    self.extend_top(vec![v], false)?;
                }
                b'e' | 0x90 => {
                    let items = self.pop_mark()?;
                    self.extend_top(items, false)?;
                }
                b's' => {
                    let v = self.pop()?;
                    let k = self.pop()?;
                    self.extend_top(vec![k, v], true)?;
                }
                b'u' => {
                    let items = self.pop_mark()?;
                    self.extend_top(items, true)?;
                }
                b'J' => {
                    let v = self.le_uint(4)? as u32 as i32;
                    self.push_leaf(PyValue::Int(i64::from(v)))?;
                }
                b'K' => {
                    let v = self.u8()?;
                    self.push_leaf(PyValue::Int(i64::from(v)))?;
                }
                b'M' => {
                    let v = self.le_uint(2)?;
                    self.push_leaf(PyValue::Int(v as i64))?;
                }
                0x8a | 0x8b => {
                    let n = if op == 0x8a { usize::from(self.u8()?) } else { self.le_uint(4)? as usize };
                    let v = self.long(n)?;
                    self.push_leaf(PyValue::Int(v))?;
                }
                b'I' | b'L' => {
                    let line = self.line()?;
                    let t = line.trim_end_matches('L');
                    let v = match t {
                        "00" => PyValue::Bool(false),
                        "01" => PyValue::Bool(true),
                        _ => match t.parse::<i64>() {
                            Ok(i) => PyValue::Int(i),
                            Err(_) => return self.err(format!("bad integer literal {line:?}")),
                        },
                    };
                    self.push_leaf(v)?;
                }
                b'G' => {
                    let b = self.take(8)?;
                    let mut a = [0u8; 8];
                    a.copy_from_slice(b);
                    self.push_leaf(PyValue::Float(f64::from_be_bytes(a)))?;
                }
                b'F' => {
                    let line = self.line()?;
                    match line.trim().parse::<f64>() {
                        Ok(f) => self.push_leaf(PyValue::Float(f))?,
                        Err(_) => return self.err(format!("bad float literal {line:?}")),
                    }
                }
                b'N' => self.push_leaf(PyValue::None)?,
                0x88 => self.push_leaf(PyValue::Bool(true))?,
                0x89 => self.push_leaf(PyValue::Bool(false))?,
                b'X' | 0x8c | 0x8d | b'U' | b'T' => {
                    let n = match op {
                        b'X' | b'T' => self.le_uint(4)?,
                        0x8d => self.le_uint(8)?,
                        _ => u64::from(self.u8()?),
                    };
                    let bytes = self.sized(n)?;
                    let s = if op == b'U' || op == b'T' {
                        bytes.iter().map(|&b| char::from(b)).collect()
                    } else {
                        match String::from_utf8(bytes) {
                            Ok(s) => s,
                            Err(_) => return self.err("string is not valid UTF-8"),
                        }
                    };
                    self.push_leaf(PyValue::Str(s))?;
                }
                b'C' | b'B' | 0x8e => {
                    let n = match op {
                        b'C' => u64::from(self.u8()?),
                        b'B' => self.le_uint(4)?,
                        _ => self.le_uint(8)?,
                    };
                    let bytes = self.sized(n)?;
                    self.push_leaf(PyValue::Bytes(bytes))?;
                }
                b'c' => {
                    let module = self.line()?;
                    let name = self.line()?;
                    self.push_leaf(PyValue::Global { module, name })?;
                }
                0x93 => {
                    let name = self.pop()?;
                    let module = self.pop()?;
                    match (module.value, name.value) {
                        (PyValue::Str(module), PyValue::Str(name)) => {
                            self.push_leaf(PyValue::Global { module, name })?
                        }
                        _ => return self.err("STACK_GLOBAL needs two strings"),
                    }
                }
                b'R' | 0x81 => {
                    let args = self.pop()?;
                    let callable = self.pop()?;
                    let item = self.call(callable, args)?;
                    self.charge(item.cost)?;
                    self.push(item)?;
                }
                b'b' => {
                    let state = self.pop()?;
                    let top = self.top_mut()?;
                    if let PyValue::Object { state: s, .. } = &mut top.value {
                        top.cost += state.cost;
                        top.depth = top.depth.max(state.depth + 1);
                        *s = Some(Box::new(state.value));
                    }
                }
                b'q' => {
                    let i = self.u8()?;
                    self.memo_put(u32::from(i))?;
                }
                b'r' => {
                    let i = self.le_uint(4)? as u32;
                    self.memo_put(i)?;
                }
                0x94 => {
                    let i = self.memo.len() as u32;
                    self.memo_put(i)?;
                }
                b'h' => {
                    let i = self.u8()?;
                    self.memo_get(u32::from(i))?;
                }
                b'j' => {
                    let i = self.le_uint(4)? as u32;
                    self.memo_get(i)?;
                }
                b'Q' => {
                    let pid = self.pop()?;
                    let t = self.persistent_load(pid.value)?;
                    self.push_leaf(PyValue::Tensor(t))?;
                }
                other => return self.err(format!("unsupported opcode 0x{other:02x}")),
            }
        }
    }

    fn sized(&mut self, n: u64) -> Result<Vec<u8>, PickleError> {
        let remaining = (self.data.len() - self.pos) as u64;
        if n > remaining {
            return self.err(format!("truncated: length {n} exceeds the {remaining} bytes left"));
        }
        Ok(self.take(n as usize)?.to_vec())
    }

    fn long(&mut self, n: usize) -> Result<i64, PickleError> {
        if n > 8 {
            return self.err(format!("integer of {n} bytes does not fit in 64 bits"));
        }
        let b = self.take(n)?;
        if n == 0 {
            return Ok(0);
        }
        let mut a = if b[n - 1] & 0x80 != 0 { [0xffu8; 8] } else { [0u8; 8] };
        a[..n].copy_from_slice(b);
        Ok(i64::from_le_bytes(a))
    }

    fn persistent_load(&mut self, pid: PyValue) -> Result<Tensor, PickleError> {
        let PyValue::Tuple(parts) = pid else {
            return self.err(format!("persistent id is a {}, expected a tuple", pid.kind()));
        };
        match parts.as_slice() {
            [
                PyValue::Str(tag),
                PyValue::Global { name, .. },
                PyValue::Str(key),
                _location,
                PyValue::Int(numel),
            ] if tag == "storage" => {
                let Some(dtype) = DType::from_storage_class(name) else {
                    return self.err(format!("unsupported storage type {name}"));
                };
                let Ok(numel) = usize::try_from(*numel) else {
                    return self.err(format!("negative storage size {numel}"));
                };
                let bytes = (numel as u64).saturating_mul(dtype.size() as u64);
                if bytes > self.limits.max_storage_bytes {
                    return self.err(format!("storage {key} of {bytes} bytes exceeds the limit"));
                }
                self.charge(bytes / 8)?;
                let key = key.clone();
                (self.load)(&key, dtype, numel).or_else(|e| self.err(format!("storage {key}: {e}")))
            }
            _ => self.err("persistent id is not ('storage', type, key, location, numel)"),
        }
    }

    fn call(&mut self, callable: Item, args: Item) -> Result<Item, PickleError> {
        let PyValue::Global { module, name } = &callable.value else {
            return self.err(format!("cannot call a {}", callable.value.kind()));
        };
        let full = format!("{module}.{name}");
        let PyValue::Tuple(a) = args.value else {
            return self.err(format!("arguments of {full} are a {}, expected a tuple", args.value.kind()));
        };
        match full.as_str() {
            "torch._utils._rebuild_tensor_v2" | "torch._utils._rebuild_tensor" => {
                let t = self.rebuild_tensor(&a)?;
                Ok(Item::leaf(PyValue::Tensor(t)))
            }
            "torch._utils._rebuild_parameter" | "torch._utils._rebuild_parameter_with_state" => {
                match a.into_iter().next() {
                    Some(PyValue::Tensor(t)) => Ok(Item::leaf(PyValue::Tensor(t))),
                    _ => self.err(format!("{full} expects a tensor as first argument")),
                }
            }
            "collections.OrderedDict" | "builtins.dict" => match a.as_slice() {
                [] => Ok(Item::leaf(PyValue::Dict(Vec::new()))),
                _ => self.err(format!("{full} with arguments is not supported")),
            },
            _ => Ok(Item {
                value: PyValue::Object { callable: full, args: a, state: None },
                depth: args.depth + 1,
                cost: args.cost + 1,
            }),
        }
    }

    fn rebuild_tensor(&mut self, a: &[PyValue]) -> Result<Tensor, PickleError> {
        let (Some(PyValue::Tensor(storage)), Some(PyValue::Int(offset)), Some(size), Some(stride)) =
            (a.first(), a.get(1), a.get(2), a.get(3))
        else {
            return self.err("_rebuild_tensor_v2 expects (storage, offset, size, stride, …)");
        };
        let size = self.usize_tuple(size, "size")?;
        let stride = self.usize_tuple(stride, "stride")?;
        if size.len() != stride.len() {
            return self.err(format!("size {size:?} and stride {stride:?} differ in length"));
        }
        let Ok(offset) = usize::try_from(*offset) else {
            return self.err(format!("negative storage offset {offset}"));
        };
        let esz = storage.dtype().size();
        let storage_numel = storage.numel();
        let numel = size.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
        let Some(numel) = numel else {
            return self.err(format!("tensor size {size:?} overflows"));
        };
        if numel > 0 {
            let span = size
                .iter()
                .zip(&stride)
                .try_fold(offset, |acc, (&d, &s)| (d - 1).checked_mul(s).and_then(|x| acc.checked_add(x)));
            match span {
                Some(last) if last < storage_numel => {}
                _ => {
                    return self.err(format!(
                        "view (offset {offset}, size {size:?}, stride {stride:?}) exceeds its storage of {storage_numel} elements"
                    ));
                }
            }
        }
        self.charge((numel * esz) as u64 / 8)?;
        let src = storage.bytes();
        let mut out = Vec::with_capacity(numel * esz);
        let mut index = vec![0usize; size.len()];
        for _ in 0..numel {
            let e = offset + index.iter().zip(&stride).map(|(i, s)| i * s).sum::<usize>();
            out.extend_from_slice(&src[e * esz..(e + 1) * esz]);
            for d in (0..size.len()).rev() {
                index[d] += 1;
                if index[d] < size[d] {
                    break;
                }
                index[d] = 0;
            }
        }
        Tensor::from_bytes(storage.dtype(), size, out).or_else(|e| self.err(e.to_string()))
    }

    fn usize_tuple(&self, v: &PyValue, what: &str) -> Result<Vec<usize>, PickleError> {
        let PyValue::Tuple(items) = v else {
            return self.err(format!("tensor {what} is a {}, expected a tuple", v.kind()));
        };
        items
            .iter()
            .map(|x| match x {
                PyValue::Int(i) if *i >= 0 => Ok(*i as usize),
                other => self.err(format!("tensor {what} entry {other:?} is not a non-negative int")),
            })
            .collect()
    }
}
