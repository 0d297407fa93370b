"""Oracle of tests/io/npy_test.cpp: .npy files written by numpy itself.

Writes case_<k>.npy into --dir with numpy (np.save, or numpy.lib.format for
versions 2.0 and 3.0) from arrays drawn with --seed, and emits for each case
meta_<k> = [dtype index (u1 i4 i8 f4 f8 b1), big-endian flag, version,
Fortran-order flag, rank, dims...] and values_<k> (the elements in C order,
little-endian; bool as u1). Fortran-order files come from F-contiguous arrays,
as numpy.save writes them (np.asfortranarray, np.c_[idx, labels]).
"""
import argparse
import os

import numpy as np

from oracle_io import emit, end

DTYPES = ["u1", "i4", "i8", "f4", "f8", "b1"]
SHAPES = [(), (0,), (7,), (3, 4), (2, 0, 5), (2, 3, 4, 5), (1,) * 32]


def draw(rng, code, shape):
    if code == "b1":
        return rng.integers(0, 2, size=shape).astype(np.bool_)
    if code[0] == "f":
        a = rng.standard_normal(size=shape).astype(code)
        if a.size >= 4:  # the special values must survive unchanged
            a.flat[:4] = [np.nan, np.inf, -np.inf, -0.0]
        return a
    info = np.iinfo(code)
    return rng.integers(info.min, info.max, size=shape, endpoint=True, dtype=code)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--dir", required=True)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)

    cases = []
    for code in DTYPES:
        for shape in SHAPES:
            cases.append((code, shape, False, (1, 0), False))
            if len(shape) > 1:
                cases.append((code, shape, False, (1, 0), True))
    cases.append(("u1", (200, 200, 16), False, (1, 0), False))
    for code in ["i4", "i8", "f4", "f8"]:
        cases.append((code, (5, 3), True, (1, 0), False))
        cases.append((code, (5, 3), True, (1, 0), True))
    for version in [(2, 0), (3, 0)]:
        cases.append(("f4", (4, 6), False, version, False))
        cases.append(("f4", (4, 6), False, version, True))
    cases.append(("i8", (1000, 4), False, (1, 0), "c_"))  # SurroundOcc-style rows

    for k, (code, shape, big, version, fortran) in enumerate(cases):
        a = draw(rng, code, shape)
        if fortran == "c_":
            a = np.c_[a[:, :3], a[:, 3]]
        stored = a.astype(a.dtype.newbyteorder(">")) if big else a
        if fortran:
            stored = np.asfortranarray(stored)
            assert stored.flags.f_contiguous and (not stored.flags.c_contiguous or stored.size <= 1 or 0 in shape)
        path = os.path.join(args.dir, f"case_{k}.npy")
        if version == (1, 0):
            np.save(path, stored)
        else:
            with open(path, "wb") as f:
                np.lib.format.write_array(f, stored, version=version)
        meta = [DTYPES.index(code), int(big), version[0], int(bool(fortran)), len(shape), *shape]
        emit(f"meta_{k}", np.array(meta, dtype=np.int64))
        emit(f"values_{k}", np.ascontiguousarray(a.astype(a.dtype.newbyteorder("<"))))
    emit("count", np.array([len(cases)], dtype=np.int64))
    end()


if __name__ == "__main__":
    main()
