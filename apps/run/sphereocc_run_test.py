"""End-to-end test of sphereocc-run: usage: sphereocc_run_test.py SPHEREOCC_RUN.

The PyTorch reference writes tiny seeded weights, a synthetic panorama (PPM)
and its own logits and labels; sphereocc-run on the same files (the image at the
network's size, so used as is) must give
labels agreeing on >= 99.99% of the voxels (the parity bound of
tests/model/parity_test.cpp), float32 logits within 1e-4 of the reference's
largest magnitude, SurroundOcc sparse rows that are exactly the occupied
voxels of its dense labels, per-stage times, and the untrained-weights
notice. Images of another size are resampled from the range --range gives
(the whole sphere by default), and it says so. Bad files exit 1 naming the file; bad usage exits 2. Exits 1 on
failure.
"""
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import cli_checks  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
CHECKS = cli_checks.Checks(sys.argv[1])
check, run = CHECKS.check, CHECKS.run


def main():
    with tempfile.TemporaryDirectory() as tmp:
        weights, image, dump = (os.path.join(tmp, n) for n in ("w.safetensors", "pano.ppm", "dump"))
        subprocess.run([sys.executable, os.path.join(ROOT, "tools/reference/sphereocc_ref/run.py"), "--config",
                        "tiny", "--seed", "7", "--write-weights", weights, "--synthetic-image", "--write-image",
                        image, "--dump", dump], check=True, capture_output=True)
        pred, sparse, logits = (os.path.join(tmp, n) for n in ("pred.npy", "sparse.npy", "logits.npy"))
        r = run("--weights", weights, "--image", image, "--out", pred, "--sparse", sparse, "--logits", logits,
                "--threads", "2")
        for stage in ("backbone", "fpn", "lifting.0", "csrr", "ser", "decoder", "forward total"):
            check(stage in r.stdout, f"no time for {stage}: {r.stdout}")
        check("not known to be trained" in r.stdout, "untrained weights not announced")
        check("used as is: 256x64" in r.stdout, f"an image of the network's size is not said to be used as is: {r.stdout}")

        labels, want = np.load(pred), np.load(os.path.join(dump, "labels.npy"))
        check(labels.dtype == np.uint8 and labels.shape == want.shape, f"labels {labels.dtype}{labels.shape}")
        agree = float((labels == want).mean())
        print(f"labels agree with the reference on {100 * agree:.4f}% of {labels.size} voxels")
        check(agree >= 0.9999, f"labels agree on {agree}")
        ours, ref = np.load(logits), np.load(os.path.join(dump, "logits.3.npy"))
        check(ours.dtype == np.float32 and ours.shape == ref.shape, f"logits {ours.dtype}{ours.shape} vs {ref.shape}")
        error = float(np.abs(ours - ref).max() / np.abs(ref).max())
        print(f"logits: max |ours - reference| / max |reference| = {error:.2e}")
        check(error <= 1e-4, f"logits error {error}")
        rows = np.load(sparse)
        check(rows.dtype == np.int64 and rows.ndim == 2 and rows.shape[1] == 4, f"sparse {rows.dtype}{rows.shape}")
        occupied = np.argwhere(labels != 0)
        check(np.array_equal(rows[:, :3], occupied), "sparse rows are not the occupied voxels in dense order")
        check(np.array_equal(rows[:, 3], labels[labels != 0]), "sparse labels differ from the dense ones")

        png = os.path.join(tmp, "pano.png")
        run("--weights", weights, "--image", png, "--out", pred, code=1, contains="pano.png")
        run("--weights", os.path.join(tmp, "none.safetensors"), "--image", image, "--out", pred, code=1,
            contains="none.safetensors: cannot open")
        small = os.path.join(tmp, "small.ppm")
        with open(small, "wb") as f:
            f.write(b"P6\n8 8\n255\n" + bytes(8 * 8 * 3))
        r = run("--weights", weights, "--image", small, "--out", pred)
        check("resampled from a 8x8 ERP of [-90.00, 90.00] deg to the network camera 256x64" in r.stdout,
              f"a full-sphere image is not said to be resampled: {r.stdout}")
        check(np.load(pred).shape == want.shape, "the resampled image gives no prediction of the grid's shape")
        r = run("--weights", weights, "--image", small, "--range", "-30,60", "--out", pred)
        check("of [-30.00, 60.00] deg" in r.stdout, f"--range is not said to be used: {r.stdout}")
        run("--weights", weights, "--image", small, "--range", "60,-30", "--out", pred, code=2, contains="--range")
        run("--weights", weights, "--image", image, code=2, contains="--out is required")
        for threads in ("0", "1025", "4294967297"):
            run("--weights", weights, "--image", image, "--out", pred, "--threads", threads, code=2,
                contains="--threads needs a whole number in [1, 1024]")
        run("--bogus", code=2, contains="unknown argument --bogus")
        run("--weights", weights, "--image", image, "--out", pred, "--threads", "nan", code=2,
            contains="--threads needs a whole number")
        run("--weights", weights, "--image", image, "--out", code=2, contains="--out needs a value")
        run("--weights", weights, "--out", pred, code=2, contains="--image (or --images, --list) is required")
        # The memory limit: a network estimated above it is refused before it is built.
        run("--weights", weights, "--image", image, "--out", pred, "--max-memory", "0.0001", code=1,
            contains="more than the limit of 0.000100 GiB")
        for limit in ("0", "-1", "nan", "1e7"):
            run("--weights", weights, "--image", image, "--out", pred, "--max-memory", limit, code=2,
                contains="--max-memory needs a number in (0, 1e+06]")
        # --precision: bf16 products where the CPU has AVX-512 BF16 (labels of this seeded network may
        # differ: it is not trained), a clear refusal where it has not; other names are usage errors.
        bf16 = "avx512_bf16" in open("/proc/cpuinfo").read()
        r = run("--weights", weights, "--image", image, "--out", pred, "--precision", "bf16", code=0 if bf16 else 1,
                contains=None if bf16 else "AVX-512 BF16")
        if bf16:
            check(np.load(pred).shape == want.shape, "--precision bf16 gives no prediction of the grid's shape")
        run("--weights", weights, "--image", image, "--out", pred, "--precision", "f16", code=2,
            contains="--precision")
        CHECKS.help_and_version(options=("--weights W.safetensors", "--image PANO", "--images DIR", "--list FILE",
                                         "--range", "--shard k/n", "--threads N", "--max-memory GIB", "--precision"))
        # --config by preset name: the preset of the weights runs, another preset names the first misfit.
        r = run("--weights", weights, "--image", image, "--out", pred, "--config", "tiny", "--threads", "2")
        check(np.array_equal(np.load(pred), labels), "--config tiny gave other labels than the file's config")
        run("--weights", weights, "--image", image, "--out", pred, "--config", "baseline", code=1,
            contains="w.safetensors")
        run("--weights", weights, "--image", image, "--out", pred, "--config", "resnet", code=1,
            contains="neither a preset")
    CHECKS.finish()


if __name__ == "__main__":
    main()
