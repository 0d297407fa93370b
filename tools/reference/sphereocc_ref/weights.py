"""safetensors files in pure Python (format: huggingface/safetensors).

Layout: N (uint64 little-endian), N bytes of JSON header, then the data.
The header maps each tensor name to {"dtype", "shape", "data_offsets":
[begin, end]} (offsets relative to the data start) plus an optional
"__metadata__" object of string values.

The writer stores float32 ("F32") only, tensors sorted by name and packed back
to back in that order, "__metadata__" first, compact JSON padded with spaces
to a multiple of 8 bytes (so every tensor is 8-byte aligned in the file), as
upstream's serialiser does for a single dtype.

The reader treats the file as hostile and checks, before reading any tensor:
the file is at least 8 bytes; N is at most MAX_HEADER_BYTES and fits the
file; the header is UTF-8 JSON, an object without duplicate keys; each entry
is an object with a known dtype, a shape of non-negative integers and two
integer offsets with begin <= end; the byte count matches dtype and shape;
the tensors tile the data section exactly (no gap, overlap or trailing
bytes); metadata values are strings. A failure raises WeightsError naming
the file (and the tensor).
"""
import json
import os
import struct

import numpy as np
import torch

MAX_HEADER_BYTES = 100 * 1024 * 1024
DTYPES = {"F32": np.dtype("<f4"), "F64": np.dtype("<f8"), "F16": np.dtype("<f2"), "I64": np.dtype("<i8"),
          "I32": np.dtype("<i4"), "I16": np.dtype("<i2"), "I8": np.dtype("i1"), "U8": np.dtype("u1"),
          "BOOL": np.dtype("?")}


class WeightsError(ValueError):
    pass


def write(path, tensors, metadata=None):
    """Writes {name: tensor} as F32 safetensors with string `metadata`.

    Raises WeightsError for a non-string metadata value or an empty or
    "__metadata__" tensor name. Tensors are converted to float32, C order;
    values are stored as they are (NaN, +-Inf, -0 and subnormals bit-exact),
    empty and 0-d tensors included.
    """
    header = {}
    if metadata:
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in metadata.items()):
            raise WeightsError(f"{path}: metadata keys and values must be strings")
        header["__metadata__"] = dict(metadata)
    blobs, offset = [], 0
    for name in sorted(tensors):
        if not name or name == "__metadata__":
            raise WeightsError(f"{path}: invalid tensor name '{name}'")
        array = torch.as_tensor(tensors[name]).detach().cpu().to(torch.float32).contiguous().numpy()
        array = array.astype("<f4", copy=False)  # keeps 0-d shapes (np.ascontiguousarray would not)
        blob = array.tobytes()
        header[name] = {"dtype": "F32", "shape": list(array.shape), "data_offsets": [offset, offset + len(blob)]}
        blobs.append(blob)
        offset += len(blob)
    text = json.dumps(header, separators=(",", ":"), ensure_ascii=False).encode("utf-8")
    text += b" " * (-len(text) % 8)
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for blob in blobs:
            f.write(blob)
    os.replace(tmp, path)


def _no_duplicates(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key '{key}'")
        out[key] = value
    return out


def read(path):
    """Returns: ({name: float tensor or other dtype as stored}, metadata dict) of a safetensors file.

    Raises WeightsError naming the file and the problem (see the module doc).
    """
    def fail(problem):
        raise WeightsError(f"{path}: {problem}")

    try:
        size = os.path.getsize(path)
        with open(path, "rb") as f:
            if size < 8:
                fail(f"file of {size} bytes is shorter than the 8-byte header length")
            (n,) = struct.unpack("<Q", f.read(8))
            if n > MAX_HEADER_BYTES:
                fail(f"header length {n} exceeds the limit {MAX_HEADER_BYTES}")
            if n > size - 8:
                fail(f"header length {n} exceeds the file ({size} bytes)")
            raw = f.read(n)
            try:
                header = json.loads(raw.decode("utf-8"), object_pairs_hook=_no_duplicates)
            except (UnicodeDecodeError, ValueError) as e:
                fail(f"header is not valid JSON: {e}")
            if not isinstance(header, dict):
                fail("header is not a JSON object")
            metadata = header.pop("__metadata__", None) or {}
            if not isinstance(metadata, dict) or not all(isinstance(v, str) for v in metadata.values()):
                fail("__metadata__ must be an object of strings")
            data_size = size - 8 - n
            entries = []
            for name, entry in header.items():
                entries.append((name,) + _check_entry(fail, name, entry))
            entries.sort(key=lambda e: e[3])
            expected = 0
            for name, dtype, shape, begin, end in entries:
                if begin != expected:
                    fail(f"tensor '{name}' starts at {begin}, expected {expected} (gap or overlap)")
                expected = end
            if expected != data_size:
                fail(f"tensors cover {expected} bytes of a {data_size}-byte data section")
            tensors = {}
            for name, dtype, shape, begin, end in entries:
                f.seek(8 + n + begin)
                blob = f.read(end - begin)
                if len(blob) != end - begin:
                    fail(f"tensor '{name}' is truncated")
                array = np.frombuffer(blob, dtype=DTYPES[dtype]).reshape(shape)
                tensors[name] = torch.from_numpy(array.astype(DTYPES[dtype].newbyteorder("="), copy=True))
            return tensors, metadata
    except OSError as e:
        raise WeightsError(f"{path}: cannot read: {e.strerror}") from None


def _check_entry(fail, name, entry):
    if not isinstance(entry, dict):
        fail(f"tensor '{name}': entry is not an object")
    dtype, shape, offsets = entry.get("dtype"), entry.get("shape"), entry.get("data_offsets")
    if dtype not in DTYPES:
        fail(f"tensor '{name}': unsupported dtype {dtype!r} (supported: {', '.join(DTYPES)})")
    if not isinstance(shape, list) or not all(isinstance(d, int) and not isinstance(d, bool) and d >= 0
                                              for d in shape):
        fail(f"tensor '{name}': shape {shape!r} is not a list of non-negative integers")
    if (not isinstance(offsets, list) or len(offsets) != 2
            or not all(isinstance(o, int) and not isinstance(o, bool) and o >= 0 for o in offsets)
            or offsets[0] > offsets[1]):
        fail(f"tensor '{name}': data_offsets {offsets!r} is not [begin, end] with 0 <= begin <= end")
    count = 1
    for d in shape:
        count *= d
    if count * DTYPES[dtype].itemsize != offsets[1] - offsets[0]:
        fail(f"tensor '{name}': {offsets[1] - offsets[0]} bytes do not hold {dtype} {shape}")
    return dtype, tuple(shape), offsets[0], offsets[1]
