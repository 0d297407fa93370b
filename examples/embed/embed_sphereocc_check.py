"""Checks examples/embed: usage: embed_sphereocc_check.py EMBED_SPHEREOCC.

The PyTorch reference writes tiny seeded weights, a synthetic panorama and
its own logits and labels; the example on the same files must write labels
agreeing with the reference's on >= 99.99% of the voxels (the parity bound of
tests/model/parity_test.cpp), print the reference's logits shape, their
largest magnitude within 1e-4 and the voxel count of every class of its
labels, and write a PNG of the grid's size at 4 pixels per voxel. A missing
file, a wrong-sized image and bad usage must fail with the file named.
"""
import os
import re
import struct
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from checks import CHECKS, ROOT  # noqa: E402

check, run = CHECKS.check, CHECKS.run


def main():
    with tempfile.TemporaryDirectory() as tmp:
        weights, image, dump, out = (os.path.join(tmp, n) for n in ("w.safetensors", "pano.ppm", "dump", "out"))
        subprocess.run([sys.executable, os.path.join(ROOT, "tools/reference/sphereocc_ref/run.py"), "--config",
                        "tiny", "--seed", "7", "--write-weights", weights, "--synthetic-image", "--write-image",
                        image, "--dump", dump], check=True, capture_output=True)
        r = run(weights, image, out)
        print(r.stdout)
        want_labels = np.load(os.path.join(dump, "labels.npy"))
        want_logits = np.load(os.path.join(dump, "logits.3.npy"))

        labels = np.load(os.path.join(out, "labels.npy"))
        check(labels.dtype == np.uint8 and labels.shape == want_labels.shape, f"labels {labels.dtype}{labels.shape}")
        agree = float((labels == want_labels).mean())
        check(agree >= 0.9999, f"labels agree with the reference on {agree}")
        shape = ", ".join(str(d) for d in want_logits.shape)
        m = re.search(r"logits: \[([0-9, ]+)\], max \|logit\| (\S+)", r.stdout)
        check(m is not None and m.group(1) == shape, f"logits shape printed is not [{shape}]")
        if m:
            largest = float(np.abs(want_logits).max())
            check(abs(float(m.group(2)) - largest) <= 1e-4 * largest, f"max |logit| {m.group(2)} vs {largest}")
        counts = np.bincount(labels.ravel(), minlength=10)
        for c in range(10):
            check(re.search(rf"class {c} .* {counts[c]} voxels", r.stdout) is not None, f"class {c} count {counts[c]}")
        check("not known to be trained" in r.stdout, "untrained weights not announced")

        with open(os.path.join(out, "bev.png"), "rb") as f:
            head = f.read(24)
        check(head[:8] == b"\x89PNG\r\n\x1a\n", "bev.png is not a PNG")
        width, height = struct.unpack(">II", head[16:24])
        check((width, height) == (4 * labels.shape[1], 4 * labels.shape[0]), f"bev.png is {width} x {height}")

        run(os.path.join(tmp, "none.safetensors"), image, out, code=1, contains="none.safetensors: cannot open")
        small = os.path.join(tmp, "small.ppm")
        with open(small, "wb") as f:
            f.write(b"P6\n8 8\n255\n" + bytes(8 * 8 * 3))
        run(weights, small, out, code=1, contains="the network needs 256x64")
        run(weights, os.path.join(tmp, "pano.gif"), out, code=1, contains="pano.gif")
        run(weights, image, code=2, contains="usage")
    CHECKS.finish()


if __name__ == "__main__":
    main()
