"""Writes the seed corpora of the fuzz targets fuzz/{npy,npz,image,scenes}_fuzz.cpp
(the safetensors corpus comes from io_safetensors_oracle.py --corpus).

  python3 tools/io_fuzz_corpus.py fuzz/corpus

Valid files from numpy and Pillow (scenes files: written here, in the format
of include/sphereocc/metrics/scene_file.hpp), plus a few cut or altered
copies so that the fuzzer starts next to the error paths. Deterministic
(fixed seed).
"""
import io
import os
import sys
import zipfile

import numpy as np
from PIL import Image, PngImagePlugin


def save_npy(a, version=None):
    f = io.BytesIO()
    if version is None:
        np.save(f, a)
    else:
        np.lib.format.write_array(f, a, version=version)
    return f.getvalue()


def npy_corpus(rng):
    files = {
        "u1": save_npy(rng.integers(0, 256, size=(3, 4), dtype=np.uint8)),
        "i4": save_npy(rng.integers(-9, 9, size=(5,), dtype=np.int32)),
        "i8_labels": save_npy(rng.integers(0, 200, size=(6, 4), dtype=np.int64)),
        "f4": save_npy(rng.standard_normal(size=(2, 3)).astype(np.float32)),
        "f8_rank0": save_npy(np.array(1.5)),
        "b1": save_npy(rng.integers(0, 2, size=(7,)).astype(np.bool_)),
        "empty": save_npy(np.zeros((0, 3), dtype=np.float32)),
        "big_endian": save_npy(np.arange(4, dtype=">i4")),
        "v2": save_npy(np.arange(3, dtype=np.float64), (2, 0)),
        "v3": save_npy(np.arange(3, dtype=np.uint8), (3, 0)),
    }
    good = files["f4"]
    files["cut_header"] = good[:40]
    files["cut_data"] = good[:-3]
    files["fortran"] = save_npy(np.asfortranarray(rng.standard_normal(size=(2, 3))))
    files["f2"] = save_npy(np.zeros(2, dtype=np.float16))
    return files


def savez(compressed, **arrays):
    f = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(f, **arrays)
    return f.getvalue()


def npz_corpus(rng):
    arrays = {"a": rng.integers(0, 9, size=(2, 3), dtype=np.uint8),
              "b": rng.standard_normal(size=(4,)).astype(np.float32)}
    files = {"stored": savez(False, **arrays), "deflated": savez(True, **arrays),
             "occ3d_like": savez(True, semantics=np.full((4, 4, 2), 17, np.uint8),
                                 mask_lidar=np.ones((4, 4, 2), np.uint8),
                                 mask_camera=np.zeros((4, 4, 2), np.uint8)),
             "empty": savez(False)}
    saved = zipfile.ZIP64_LIMIT, zipfile.ZIP_FILECOUNT_LIMIT
    zipfile.ZIP64_LIMIT, zipfile.ZIP_FILECOUNT_LIMIT = 0, 1
    try:
        files["zip64"] = savez(False, **arrays)
    finally:
        zipfile.ZIP64_LIMIT, zipfile.ZIP_FILECOUNT_LIMIT = saved
    files["cut"] = files["deflated"][:-30]
    return files


def image_corpus(rng):
    files = {}
    for channels, mode in [(1, "L"), (2, "LA"), (3, "RGB"), (4, "RGBA")]:
        a = rng.integers(0, 256, size=(5, 7, channels), dtype=np.uint8)
        im = Image.fromarray(a[:, :, 0] if channels == 1 else a, mode)
        f = io.BytesIO()
        im.save(f, format="PNG")
        files[f"png_{mode}"] = f.getvalue()
        if channels in (1, 3):
            f = io.BytesIO()
            im.save(f, format="PPM")
            files[f"ppm_{mode}"] = f.getvalue()
    text = PngImagePlugin.PngInfo()
    text.add_text("Comment", "x")
    f = io.BytesIO()
    Image.fromarray(rng.integers(0, 256, size=(3, 3, 3), dtype=np.uint8), "RGB").save(f, format="PNG", pnginfo=text)
    files["png_text"] = f.getvalue()
    files["png_cut"] = files["png_RGB"][:-20]
    files["ppm_comment"] = b"P6 # comment\n2 1\n255\nabcdef"
    return files


def scenes_corpus():
    good = b"# sequence or frame, fine scene\nseq_a 3\nseq_b forest tracks\n\n  seq_b_0003\t12  \n"
    return {
        "good": good,
        "crlf_bom": b"\xef\xbb\xbf" + good.replace(b"\n", b"\r\n"),
        "names": b"".join(b"n%d  %s\n" % (i, name) for i, name in enumerate(
            [b"Central Functional Zone", b"mixed residential-commercial districts", b"rural roads",
             b"VILLAGE ACCESS LANES", b"farm field tracks"])),
        "utf8_name": "s\u00e9quence_\u6771 07\n".encode(),
        "no_end": b"last 13",
        "duplicate": b"a 1\nb 2\na 1\n",
        "unknown": b"a 14\nb urban\n",
        "nul": b"a 1\n\0 2\n",
        "lone_cr": b"a 1\rb 2\n",
        "overlong": b"x" * 4095 + b" 1\n",
        "bad_utf8": b"a\xff\xfe 1\n",
        "comments_only": b"# nothing\n\n",
    }


def main():
    root = sys.argv[1]
    rng = np.random.default_rng(5)
    for target, files in [("npy", npy_corpus(rng)), ("npz", npz_corpus(rng)), ("image", image_corpus(rng)),
                          ("scenes", scenes_corpus())]:
        os.makedirs(os.path.join(root, target), exist_ok=True)
        for name, data in files.items():
            with open(os.path.join(root, target, name), "wb") as f:
                f.write(data)


if __name__ == "__main__":
    main()
