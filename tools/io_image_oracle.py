"""Oracle of tests/io/png_test.cpp and tests/io/ppm_test.cpp: Pillow.

  --seed S --dir D   writes PNG and PPM/PGM files with Pillow into D, from
                     images drawn with seed S: png_<k>.png for every channel
                     count (L, LA, RGB, RGBA) and several sizes, compression
                     levels and a text chunk; a large noisy RGBA image (several
                     IDAT chunks); ppm_<k>.ppm / .pgm. Emits pixels_<k> (height,
                     width, channels) for each, and the counts.
  --check D          reads every ours_*.png / ours_*.ppm / ours_*.pgm in D
                     (written by the library) with Pillow and emits
                     check_<file stem> (height, width, channels) for each.
"""
import argparse
import glob
import os

import numpy as np
from PIL import Image, PngImagePlugin

from oracle_io import emit, end

MODES = {1: "L", 2: "LA", 3: "RGB", 4: "RGBA"}


def draw(rng, height, width, channels, smooth):
    if smooth:  # gradients and a little noise: every PNG filter has something to win
        y, x = np.mgrid[0:height, 0:width]
        base = np.stack([(x * 3 + y * c * 5) % 256 for c in range(1, channels + 1)], axis=-1)
        noise = rng.integers(0, 4, size=base.shape)
        return ((base + noise) % 256).astype(np.uint8)
    return rng.integers(0, 256, size=(height, width, channels), dtype=np.uint8)


def as_pillow(a):
    channels = a.shape[2]
    return Image.fromarray(a[:, :, 0] if channels == 1 else a, MODES[channels])


def generate(args):
    rng = np.random.default_rng(args.seed)
    pngs = []
    for channels in (1, 2, 3, 4):
        for height, width in [(1, 1), (int(rng.integers(1, 40)), int(rng.integers(1, 40))), (37, 53)]:
            for smooth in (False, True):
                pngs.append((draw(rng, height, width, channels, smooth), {}))
    text = PngImagePlugin.PngInfo()
    text.add_text("Comment", "ancillary chunks are ignored")
    pngs.append((draw(rng, 20, 30, 3, True), {"pnginfo": text, "compress_level": 9}))
    pngs.append((draw(rng, 20, 30, 4, True), {"compress_level": 0}))
    pngs.append((draw(rng, 20, 30, 1, True), {"optimize": True}))
    pngs.append((draw(rng, 200, 300, 4, False), {}))  # ~240 KB of noise: several IDAT chunks
    for k, (a, options) in enumerate(pngs):
        as_pillow(a).save(os.path.join(args.dir, f"png_{k}.png"), format="PNG", **options)
        emit(f"png_pixels_{k}", a)

    ppms = [draw(rng, 1, 1, 3, False), draw(rng, 23, 17, 3, False), draw(rng, 9, 31, 1, False)]
    for k, a in enumerate(ppms):
        suffix = "ppm" if a.shape[2] == 3 else "pgm"
        as_pillow(a).save(os.path.join(args.dir, f"ppm_{k}.{suffix}"), format="PPM")
        emit(f"ppm_pixels_{k}", a)
    emit("counts", np.array([len(pngs), len(ppms)], dtype=np.int64))


def check(args):
    for path in sorted(glob.glob(os.path.join(args.check, "ours_*"))):
        with Image.open(path) as im:
            a = np.asarray(im)
        if a.ndim == 2:
            a = a[:, :, None]
        emit("check_" + os.path.splitext(os.path.basename(path))[0], a)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int)
    parser.add_argument("--dir")
    parser.add_argument("--check")
    args = parser.parse_args()
    if args.check:
        check(args)
    else:
        generate(args)
    end()


if __name__ == "__main__":
    main()
