#!/usr/bin/env python3
"""Independent reference values for the .pt importer tests (no torch needed).

Reads torch zip archives with Python's own `zipfile` and `pickle` (a custom Unpickler supplies the
torch globals and persistent storages, decoded with `struct`), and prints for every tensor key its
dtype, shape, the wrapping u64 sum of the element bit patterns, the sequential f64 sum, and the
first and last element bit patterns. The Rust tests assert the printed values.

Usage: python3 pt_reference.py <file.pt> [...]
"""
import pickle
import struct
import sys
import zipfile

FMT = {"FloatStorage": ("f", "I", 4, "float32"), "DoubleStorage": ("d", "Q", 8, "float64"),
       "LongStorage": ("q", "Q", 8, "int64")}


class Tensor:
    def __init__(self, kind, values, bits, shape):
        self.kind, self.values, self.bits, self.shape = kind, values, bits, shape


def load(path):
    z = zipfile.ZipFile(path)
    pkl = [n for n in z.namelist() if n.endswith("data.pkl")][0]
    prefix = pkl[: -len("data.pkl")]

    class Storage:
        def __init__(self, cls, key, numel):
            fmt, bfmt, size, _ = FMT[cls]
            raw = z.read(prefix + "data/" + key)[: numel * size]
            self.cls = cls
            self.values = struct.unpack("<%d%s" % (numel, fmt), raw)
            self.bits = struct.unpack("<%d%s" % (numel, bfmt), raw)

    def rebuild(storage, offset, size, stride, *rest):
        idx = [offset]
        for d, s in zip(size, stride):
            idx = [i + k * s for i in idx for k in range(d)]
        return Tensor(FMT[storage.cls][3], [storage.values[i] for i in idx],
                      [storage.bits[i] for i in idx], tuple(size))

    class U(pickle.Unpickler):
        def find_class(self, module, name):
            if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
                return rebuild
            if module == "torch" and name.endswith("Storage"):
                return name
            if (module, name) == ("collections", "OrderedDict"):
                return dict
            raise pickle.UnpicklingError(f"unexpected global {module}.{name}")

        def persistent_load(self, pid):
            _, cls, key, _, numel = pid
            return Storage(cls, key, numel)

    return U(z.open(pkl)).load()


for path in sys.argv[1:]:
    print(path)
    for k, v in load(path).items():
        if isinstance(v, Tensor):
            s = 0.0
            for x in v.values:
                s += x
            bsum = sum(v.bits) % (1 << 64)
            print(f"  {k}: {v.kind} {v.shape} bitsum={bsum} sum={s!r} first=0x{v.bits[0]:x} last=0x{v.bits[-1]:x}")
        else:
            print(f"  {k}: {type(v).__name__} {v!r}")
