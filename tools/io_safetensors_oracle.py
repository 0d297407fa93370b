"""Oracle of tests/io/safetensors_test.cpp and generator of the fuzz seed corpus.

An independent Python writer of the safetensors format, following upstream's
serialize (safetensors/src/tensor.rs, `prepare`): tensors sorted by dtype
(upstream's enum order, largest first) then by name, offsets back to back,
"__metadata__" first, compact JSON as serde_json prints it, the header padded
with spaces to a multiple of 8.

  --seed S --dir D   writes D/reference.safetensors (as upstream writes it),
                     D/unaligned.safetensors (header padded to 8k+3, so data
                     is misaligned), D/unsorted.safetensors (entries in
                     reverse, extra whitespace, an unknown field, metadata
                     last) from tensors drawn with seed S, and emits for each
                     tensor k, in name order: name_k (UTF-8 bytes), dtype_k
                     (index in DTYPES), shape_k, data_k (raw bytes); and
                     meta_key_k / meta_value_k for the metadata.
  --corpus D         writes the fuzz seed corpus: good_*.safetensors that
                     must load, bad_*.safetensors that must be rejected
                     (tests/io/safetensors_test.cpp names the error of each).
"""
import argparse
import json
import os
import struct

import numpy as np

from oracle_io import emit, end

DTYPES = ["BOOL", "F4", "F6_E2M3", "F6_E3M2", "U8", "I8", "F8_E5M2", "F8_E4M3", "F8_E8M0",
          "F8_E4M3FNUZ", "F8_E5M2FNUZ", "I16", "U16", "F16", "BF16", "I32", "U32", "F32", "C64",
          "F64", "I64", "U64"]
BITS = {"BOOL": 8, "F4": 4, "F6_E2M3": 6, "F6_E3M2": 6, "U8": 8, "I8": 8, "F8_E5M2": 8, "F8_E4M3": 8,
        "F8_E8M0": 8, "F8_E4M3FNUZ": 8, "F8_E5M2FNUZ": 8, "I16": 16, "U16": 16, "F16": 16, "BF16": 16,
        "I32": 32, "U32": 32, "F32": 32, "C64": 64, "F64": 64, "I64": 64, "U64": 64}
NUMPY = {"U8": np.uint8, "I8": np.int8, "I16": np.int16, "U16": np.uint16, "I32": np.int32,
         "U32": np.uint32, "I64": np.int64, "U64": np.uint64}


def draw_data(rng, dtype, shape):
    n = int(np.prod(shape, dtype=np.int64))
    if dtype == "BOOL":
        return rng.integers(0, 2, size=n).astype(np.uint8).tobytes()
    if dtype in NUMPY:
        info = np.iinfo(NUMPY[dtype])
        return rng.integers(info.min, info.max, size=n, endpoint=True, dtype=NUMPY[dtype]).tobytes()
    if dtype in ("F16", "F32", "F64"):
        a = rng.standard_normal(size=n).astype({"F16": "<f2", "F32": "<f4", "F64": "<f8"}[dtype])
        if n >= 3:
            a[:3] = [np.nan, np.inf, -0.0]
        return a.tobytes()
    if dtype == "BF16":  # float32 rounded to its top 16 bits, to nearest even
        bits = rng.standard_normal(size=n).astype("<f4").view("<u4").astype(np.uint64)
        return ((bits + 0x7FFF + ((bits >> 16) & 1)) >> 16).astype("<u2").tobytes()
    if dtype == "C64":
        return rng.standard_normal(size=2 * n).astype("<f4").tobytes()
    return rng.integers(0, 256, size=n * BITS[dtype] // 8, dtype=np.uint8).tobytes()  # fp8/fp4/fp6: any bits


def draw_tensors(rng):
    """Returns {name: (dtype, shape, bytes)} covering every dtype, rank 0, empty tensors and odd names."""
    tensors = {}
    names = iter(["layer.0.weight", "layer.0.bias", "", 'quote"and\\backslash', "ctrl\x01\x1f\n\t",
                  "\u00fcml\u00e4ut.\u03b2", "emoji\U0001f600", "del\x7f"])
    for k, dtype in enumerate(DTYPES):
        if dtype in ("F4",):
            shape = [2, 3]
        elif dtype.startswith("F6"):
            shape = [4]
        else:
            rank = int(rng.integers(0, 4))
            shape = [int(d) for d in rng.integers(1, 5, size=rank)]
        name = next(names, f"t{k}.{dtype.lower()}")
        tensors[name] = (dtype, shape, draw_data(rng, dtype, shape))
    tensors["empty.f32"] = ("F32", [3, 0], b"")
    tensors["scalar.i64"] = ("I64", [], draw_data(rng, "I64", []))
    return tensors


def layout(tensors):
    """Upstream's order: dtype descending, then name (UTF-8 byte order)."""
    return sorted(tensors.items(), key=lambda kv: (-DTYPES.index(kv[1][0]), kv[0].encode()))


def header_json(items, metadata, extra_field=False):
    header = {}
    if metadata:
        header["__metadata__"] = metadata
    offset = 0
    for name, (dtype, shape, data) in items:
        info = {"dtype": dtype, "shape": shape, "data_offsets": [offset, offset + len(data)]}
        if extra_field:
            info["comment"] = {"nested": [1, 2.5, None, True]}
        header[name] = info
        offset += len(data)
    return json.dumps(header, separators=(",", ":"), ensure_ascii=False)


def assemble(header_text, datas, pad_to=8, pad_extra=0):
    h = header_text.encode("utf-8")
    h += b" " * ((-len(h)) % pad_to + pad_extra)
    return struct.pack("<Q", len(h)) + h + b"".join(datas)


def serialize(tensors, metadata):
    items = layout(tensors)
    return assemble(header_json(items, metadata), [d for _, (_, _, d) in items])


def write(path, data):
    with open(path, "wb") as f:
        f.write(data)


def reference_files(args):
    rng = np.random.default_rng(args.seed)
    tensors = draw_tensors(rng)
    metadata = {"format": "pt", "note": "\u00e9\"\n\\", "": "empty key"}
    metadata = dict(sorted(metadata.items(), key=lambda kv: kv[0].encode()))
    items = layout(tensors)
    datas = [d for _, (_, _, d) in items]
    write(os.path.join(args.dir, "reference.safetensors"), serialize(tensors, metadata))
    # Misaligned: 8k + 3 header bytes put every tensor at an odd address.
    write(os.path.join(args.dir, "unaligned.safetensors"),
          assemble(header_json(items, metadata), datas, pad_extra=3))
    # Unsorted JSON, whitespace before and after, an ignored field, metadata last.
    header = json.loads(header_json(items, {}, extra_field=True))
    reordered = dict(reversed(list(header.items())))
    reordered["__metadata__"] = metadata
    text = "\n\t " + json.dumps(reordered, ensure_ascii=True, indent=1) + " \r\n"
    write(os.path.join(args.dir, "unsorted.safetensors"), assemble(text, datas, pad_to=1))

    for k, (name, (dtype, shape, data)) in enumerate(sorted(tensors.items(), key=lambda kv: kv[0].encode())):
        emit(f"name_{k}", np.frombuffer(name.encode(), dtype=np.uint8))
        emit(f"dtype_{k}", np.array([DTYPES.index(dtype)], dtype=np.int64))
        emit(f"shape_{k}", np.array(shape, dtype=np.int64))
        emit(f"data_{k}", np.frombuffer(data, dtype=np.uint8))
    for k, (key, value) in enumerate(metadata.items()):
        emit(f"meta_key_{k}", np.frombuffer(key.encode(), dtype=np.uint8))
        emit(f"meta_value_{k}", np.frombuffer(value.encode(), dtype=np.uint8))
    emit("counts", np.array([len(tensors), len(metadata)], dtype=np.int64))


def raw(header, data=b""):
    """A file with `header` (str or bytes) taken verbatim: its length is not padded."""
    h = header.encode("utf-8") if isinstance(header, str) else header
    return struct.pack("<Q", len(h)) + h + data


def entry(dtype="F32", shape=(1,), offsets=(0, 4)):
    return ('{"dtype":"%s","shape":[%s],"data_offsets":[%s]}'
            % (dtype, ",".join(str(d) for d in shape), ",".join(str(o) for o in offsets)))


def corpus(directory):
    rng = np.random.default_rng(1)
    f4 = b"\0\0\x80\x3f"
    good = {
        "empty": serialize({}, {}),
        "metadata_only": serialize({}, {"framework": "pt"}),
        "metadata_null": raw('{"__metadata__":null}'),
        "whitespace": raw(' \t\n{"t":' + entry() + "}\r\n ", f4),
        "rank0_and_empty": serialize({"s": ("I32", [], b"\1\0\0\0"), "z": ("F64", [0, 7], b"")}, {}),
        "unsorted": raw('{"b":' + entry(offsets=(4, 8)) + ',"a":' + entry() + "}", f4 + f4),
        "unaligned": raw('{"t":' + entry("F64", (1,), (0, 8)) + "}", b"\0" * 8),
        "sub_byte": serialize({"f4": ("F4", [2, 2], b"\x12\x34"), "f6": ("F6_E2M3", [4], b"\1\2\3")}, {}),
        "reference": serialize(draw_tensors(rng), {"format": "pt"}),
        "unknown_field": raw('{"t":{"dtype":"F32","x":{"y":[1,{"z":null}]},"shape":[1],"data_offsets":[0,4]}}', f4),
        "escapes": raw('{"\\u00e9\\ud83d\\ude00\\n\\"":' + entry() + "}", f4),
    }
    one = '{"t":' + entry() + "}"
    bad = {
        "header_too_small_empty": b"",
        # Valid upstream, but over the library's int64 extents (docs/io.md).
        "huge_dimension_empty": raw('{"z":' + entry("U8", (0, 18446744073709551615), (0, 0)) + "}"),
        "header_too_small": b"\x08\0\0",
        "header_too_large": struct.pack("<Q", 100_000_001) + b"{}",
        "header_length_max": struct.pack("<Q", 2**64 - 1) + b"{}",
        "header_length_past_end": struct.pack("<Q", 60) + b'{"t":{}}',
        "non_utf8": raw(b"\xff"),
        "utf8_overlong": raw(b'{"\xc0\xaf":' + entry().encode() + b"}", f4),
        "utf8_surrogate": raw(b'{"\xed\xa0\x80":' + entry().encode() + b"}", f4),
        "utf8_truncated": raw(b'{"t":' + entry().encode() + b"}\xe2\x82", f4),
        "not_json": raw("{"),
        "empty_header": raw(""),
        "not_an_object": raw("[]"),
        "trailing_characters": raw(one + "x", f4),
        "trailing_nul": raw(one + "\0", f4),
        "trailing_comma": raw('{"t":' + entry() + ",}", f4),
        "shape_float": raw('{"t":' + entry(shape=("1.0",)) + "}", f4),
        "shape_exponent": raw('{"t":' + entry(shape=("1e0",)) + "}", f4),
        "shape_negative": raw('{"t":' + entry(shape=("-1",)) + "}", f4),
        "shape_minus_zero": raw('{"t":' + entry(shape=("-0",)) + "}", f4),
        "shape_leading_zero": raw('{"t":' + entry(shape=("01",)) + "}", f4),
        "shape_string": raw('{"t":' + entry(shape=('"1"',)) + "}", f4),
        "offset_over_u64": raw('{"t":' + entry(offsets=(0, 18446744073709551616)) + "}", f4),
        "deep_nesting": raw('{"t":{"x":' + "[" * 200 + "]" * 200 + "}}"),
        "control_character": raw('{"a\x01":' + entry() + "}", f4),
        "lone_surrogate": raw('{"\\ud800":' + entry() + "}", f4),
        "bad_escape": raw('{"\\x":' + entry() + "}", f4),
        "unknown_dtype": raw('{"t":' + entry("F31") + "}", f4),
        "lowercase_dtype": raw('{"t":' + entry("f32") + "}", f4),
        "missing_shape": raw('{"t":{"dtype":"F32","data_offsets":[0,4]}}', f4),
        "duplicate_field": raw('{"t":{"dtype":"F32","dtype":"F32","shape":[1],"data_offsets":[0,4]}}', f4),
        "offsets_three": raw('{"t":' + entry(offsets=(0, 4, 8)) + "}", f4),
        "offsets_one": raw('{"t":' + entry(offsets=(0,)) + "}", f4),
        "duplicate_key": raw('{"t":' + entry() + ',"t":' + entry() + "}", f4),
        "duplicate_metadata_key": raw('{"__metadata__":{"a":"1","a":"2"}}'),
        "duplicate_metadata": raw('{"__metadata__":{},"__metadata__":{}}'),
        "metadata_not_string": raw('{"__metadata__":{"a":1}}'),
        "tensor_named_metadata": raw('{"__metadata__":' + entry() + "}", f4),
        "entry_as_array": raw('{"t":["F32",[1],[0,4]]}', f4),
        "dtype_as_map": raw('{"t":{"dtype":{"F32":null},"shape":[1],"data_offsets":[0,4]}}', f4),
        "offsets_gap": raw('{"a":' + entry() + ',"b":' + entry(offsets=(8, 12)) + "}", f4 * 3),
        "offsets_overlap": raw('{"a":' + entry("F64", (1,), (0, 8)) + ',"b":' + entry(offsets=(4, 8)) + "}", f4 * 3),
        "offsets_reversed": raw('{"t":' + entry(offsets=(4, 0)) + "}", f4),
        "offsets_not_from_zero": raw('{"t":' + entry(offsets=(4, 8)) + "}", f4 * 2),
        "shape_mismatch": raw('{"t":' + entry("I32", (2, 2), (0, 4)) + "}", f4),
        "shape_overflow": raw('{"t":' + entry("I32", (2, 18446744073709551614), (0, 16)) + "}", b"\0" * 16),
        "bits_overflow": raw('{"t":' + entry("I32", (2, 9223372036854775807), (0, 16)) + "}", b"\0" * 16),
        "misaligned_slice": raw('{"t":' + entry("F4", (3,), (0, 2)) + "}", b"\0\0"),
        "trailing_bytes": raw(one, f4 + b"extra_bogus_data_for_polyglot_file"),
        "missing_data": raw(one, f4[:2]),
        "json_attack": raw("{" + ",".join(f'"weight_{i}":' + entry("F32", (2, 2), (0, 16)) for i in range(10))
                           + "}", b"\0" * 16),
    }
    for name, data in good.items():
        write(os.path.join(directory, f"good_{name}.safetensors"), data)
    for name, data in bad.items():
        write(os.path.join(directory, f"bad_{name}.safetensors"), data)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int)
    parser.add_argument("--dir")
    parser.add_argument("--corpus")
    args = parser.parse_args()
    if args.corpus:
        corpus(args.corpus)
    else:
        reference_files(args)
    end()


if __name__ == "__main__":
    main()
