"""Peer of bench/io/formats_bench.cpp: numpy and Pillow on the same files.

  io_formats.py --make DIR   writes the inputs (fixed seed):
      labels.npz  an Occ3D-like frame (np.savez_compressed, uint8 200x200x16 x 3)
      occ.npy     SurroundOcc-like GT, int64 (100000, 4) rows [x, y, z, label]
      erp.png     a 5188 x 1979 RGB synthetic ERP image (Pillow, zlib level 6)
  io_formats.py --time DIR   times, single-threaded, each read (and the PNG
      encode) over 51 runs and prints the medians in seconds as JSON.
"""
import argparse
import io
import json
import os
import time

import numpy as np
from PIL import Image


def make(directory):
    rng = np.random.default_rng(0)
    semantics = np.full((200, 200, 16), 17, dtype=np.uint8)
    occupied = rng.random(semantics.shape) < 0.1
    semantics[occupied] = rng.integers(0, 17, size=int(occupied.sum()), dtype=np.uint8)
    np.savez_compressed(os.path.join(directory, "labels.npz"), semantics=semantics,
                        mask_lidar=(rng.random(semantics.shape) < 0.3).astype(np.uint8),
                        mask_camera=(rng.random(semantics.shape) < 0.5).astype(np.uint8))
    occ = np.concatenate([rng.integers(0, 200, size=(100000, 2)), rng.integers(0, 16, size=(100000, 1)),
                          rng.integers(1, 10, size=(100000, 1))], axis=1).astype(np.int64)
    np.save(os.path.join(directory, "occ.npy"), occ)
    # Smooth structure plus sensor-like noise, roughly as compressible as a photograph.
    y, x = np.mgrid[0:1979, 0:5188].astype(np.float32)
    base = np.stack([128 + 80 * np.sin(x / 97.0 + c) * np.cos(y / 61.0 - c) for c in range(3)], axis=-1)
    noisy = base + rng.normal(0, 3, size=base.shape)
    Image.fromarray(np.clip(noisy, 0, 255).astype(np.uint8), "RGB").save(os.path.join(directory, "erp.png"))


def median_time(fn, runs=51):
    fn()
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def load_png(path):
    with Image.open(path) as im:
        return np.asarray(im)


def timings(directory):
    def labels():
        with np.load(os.path.join(directory, "labels.npz")) as z:
            return z["semantics"], z["mask_lidar"], z["mask_camera"]

    pixels = load_png(os.path.join(directory, "erp.png"))

    def encode():
        Image.fromarray(pixels, "RGB").save(io.BytesIO(), format="PNG")

    return {
        "numpy_occ3d_labels": median_time(labels),
        "numpy_npy": median_time(lambda: np.load(os.path.join(directory, "occ.npy"))),
        "pillow_read_png": median_time(lambda: load_png(os.path.join(directory, "erp.png")), runs=11),
        "pillow_encode_png": median_time(encode, runs=5),
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--make")
    parser.add_argument("--time")
    args = parser.parse_args()
    if args.make:
        make(args.make)
    if args.time:
        print(json.dumps(timings(args.time)))


if __name__ == "__main__":
    main()
