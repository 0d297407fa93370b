"""Oracle of tests/io/npz_test.cpp: .npz archives written by numpy itself.

Writes into --dir, from arrays drawn with --seed:
- stored.npz (np.savez) and deflated.npz (np.savez_compressed), each holding
  one array of every dtype the library reads, named a_<dtype>;
- zip64.npz: np.savez with Python's zipfile limits lowered, so that it writes
  zip64 sizes in the central directory and zip64 end records;
- labels.npz: an Occ3D-like frame (np.savez_compressed with semantics,
  mask_lidar, mask_camera, uint8 200x200x16) and broken variants
  labels_{missing,extra,dtype,shape}.npz.
Emits every array as a_<dtype> (bool as u1) with its shape as shape_a_<dtype>,
and the three Occ3D arrays.
"""
import argparse
import os
import zipfile

import numpy as np

from oracle_io import emit, end


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--dir", required=True)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)

    arrays = {
        "a_u1": rng.integers(0, 256, size=(3, 5), dtype=np.uint8),
        "a_i4": rng.integers(-2**31, 2**31, size=(7,), dtype=np.int32),
        "a_i8": rng.integers(-2**63, 2**63 - 1, size=(2, 2, 2), dtype=np.int64),
        "a_f4": rng.standard_normal(size=(4, 1, 3)).astype(np.float32),
        "a_f8": rng.standard_normal(size=()),
        "a_b1": rng.integers(0, 2, size=(9,)).astype(np.bool_),
        "a_empty": np.zeros((0, 3), dtype=np.float32),
    }
    arrays["a_f8"] = np.array(arrays["a_f8"])
    # SurroundOcc-style rows [i, j, k, label] built with np.c_ from np.argwhere:
    # F-contiguous, so numpy saves them in Fortran order.
    volume = rng.integers(0, 4, size=(3, 2, 2))
    arrays["a_fortran"] = np.c_[np.argwhere(volume != 0), volume[volume != 0]]
    assert arrays["a_fortran"].flags.f_contiguous and not arrays["a_fortran"].flags.c_contiguous
    np.savez(os.path.join(args.dir, "stored.npz"), **arrays)
    np.savez_compressed(os.path.join(args.dir, "deflated.npz"), **arrays)

    saved = zipfile.ZIP64_LIMIT, zipfile.ZIP_FILECOUNT_LIMIT
    zipfile.ZIP64_LIMIT, zipfile.ZIP_FILECOUNT_LIMIT = 0, 1
    try:
        np.savez(os.path.join(args.dir, "zip64.npz"), **arrays)
    finally:
        zipfile.ZIP64_LIMIT, zipfile.ZIP_FILECOUNT_LIMIT = saved
    with np.load(os.path.join(args.dir, "zip64.npz")) as check:
        assert all(np.array_equal(check[k], v) for k, v in arrays.items())

    # Occ3D-like: free space (17) mostly, a few classes, sparse masks.
    semantics = np.full((200, 200, 16), 17, dtype=np.uint8)
    occupied = rng.random(semantics.shape) < 0.1
    semantics[occupied] = rng.integers(0, 17, size=int(occupied.sum()), dtype=np.uint8)
    mask_lidar = (rng.random(semantics.shape) < 0.3).astype(np.uint8)
    mask_camera = (rng.random(semantics.shape) < 0.5).astype(np.uint8)
    labels = dict(semantics=semantics, mask_lidar=mask_lidar, mask_camera=mask_camera)
    np.savez_compressed(os.path.join(args.dir, "labels.npz"), **labels)
    # Broken variants for the reader's checks.
    broken = {
        "missing": {k: v for k, v in labels.items() if k != "mask_camera"},
        "extra": dict(labels, flow=np.zeros(3, dtype=np.float32)),
        "dtype": dict(labels, semantics=semantics.astype(np.int32)),
        "shape": dict(labels, mask_lidar=mask_lidar[:, :, :15]),
    }
    for name, members in broken.items():
        np.savez_compressed(os.path.join(args.dir, f"labels_{name}.npz"), **members)

    for name, a in arrays.items():
        emit(name, a)
        # emit() turns rank 0 into rank 1 (np.ascontiguousarray), so shapes go apart.
        emit("shape_" + name, np.array(a.shape, dtype=np.int64))
    emit("semantics", semantics)
    emit("mask_lidar", mask_lidar)
    emit("mask_camera", mask_camera)
    end()


if __name__ == "__main__":
    main()
