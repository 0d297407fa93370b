"""Writes arrays to stdout in the wire format of tests/support/python_oracle.hpp.

Oracle scripts call emit(name, array) for every array the C++ test reads, then
end(). Arrays are written as little-endian C-order bytes.
"""
import sys

import numpy as np

_DTYPES = {np.dtype("float32"): "f4", np.dtype("float64"): "f8",
           np.dtype("int32"): "i4", np.dtype("int64"): "i8", np.dtype("uint8"): "u1"}


def emit(name, array):
    a = np.ascontiguousarray(array).reshape(np.shape(array))
    if a.dtype == np.bool_:
        a = a.astype(np.uint8)
    code = _DTYPES[a.dtype]
    header = f"array {name} {code} {a.ndim} {' '.join(str(d) for d in a.shape)}\n"
    sys.stdout.buffer.write(header.encode())
    sys.stdout.buffer.write(a.astype(a.dtype.newbyteorder("<"), copy=False).tobytes())


def end():
    sys.stdout.buffer.write(b"end\n")
    sys.stdout.buffer.flush()
