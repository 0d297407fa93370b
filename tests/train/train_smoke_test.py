"""Smoke test of tools/train: usage: train_smoke_test.py SPHEREOCC_SIM SPHEREOCC_RUN.

Three iterations of the CI configuration (tools/train/smoke_config.json) on
2 training frames, twice: once straight through, once stopped after 2 and
resumed. Checks: the loss on frame 0 falls between its first and second
visit; the resumed run ends with the same weights and loss history, bit for
bit, as the straight one; the weights carry the trained provenance, and
sphereocc-run reads them, prints that provenance without the untrained
notice, and gives logits within 1e-4 (of the largest magnitude) of the
PyTorch model's on a held-out frame. Exits 1 on failure.
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
import torch

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(ROOT, "tools", "train"))
sys.path.insert(0, os.path.join(ROOT, "tools", "reference"))
import frames  # noqa: E402
from sphereocc_ref import images, store, weights  # noqa: E402

FAILURES = []


def check(ok, what):
    if not ok:
        FAILURES.append(what)
        print("FAIL:", what)


def train(sim, out, *extra):
    subprocess.run([sys.executable, os.path.join(ROOT, "tools", "train", "train.py"), "--sim", sim, "--out", out,
                    "--config", os.path.join(ROOT, "tools", "train", "smoke_config.json"), "--iterations", "3",
                    "--frames", "2", "--weight-frames", "2", "--seed", "3", "--log-every", "1", *extra], check=True)


def main():
    sim, run = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as tmp:
        straight, resumed = os.path.join(tmp, "straight"), os.path.join(tmp, "resumed")
        train(sim, straight)
        train(sim, resumed, "--stop-after", "2")
        check(not os.path.exists(os.path.join(resumed, "weights.safetensors")), "weights written before the end")
        train(sim, resumed, "--resume")

        history = torch.load(os.path.join(straight, "checkpoint.pt"))["history"]
        print("losses:", [round(row[1], 4) for row in history])
        check(history[2][1] < history[0][1], f"loss on frame 0 did not fall: {history[0][1]} -> {history[2][1]}")
        check(history == torch.load(os.path.join(resumed, "checkpoint.pt"))["history"], "resumed history differs")
        a, meta = weights.read(os.path.join(straight, "weights.safetensors"))
        b, _ = weights.read(os.path.join(resumed, "weights.safetensors"))
        check(a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a), "resumed weights differ")
        provenance = meta.get("sphereocc_provenance", "")
        check(provenance.startswith("trained on synthetic scenes") and "3 iterations" in provenance
              and "seed 3" in provenance and "not the paper's weights" in provenance, f"provenance '{provenance}'")
        check(os.path.getsize(os.path.join(straight, "loss.png")) > 100, "no loss curve")

        model = store.load(os.path.join(straight, "weights.safetensors"))
        seed, category = frames.heldout_frame(0)
        frame_dir = os.path.join(tmp, "frame")
        frames.render(sim, seed, category, model.config.image_width, model.config.image_height, frame_dir)
        image_path = os.path.join(frame_dir, "image.png")
        with torch.no_grad():
            ref = model(images.normalise(images.read_image(image_path), model.config))[-1][0].numpy()
        logits, labels = os.path.join(tmp, "logits.npy"), os.path.join(tmp, "labels.npy")
        r = subprocess.run([run, "--weights", os.path.join(straight, "weights.safetensors"), "--image", image_path,
                            "--out", labels, "--logits", logits, "--threads", "2"], capture_output=True, text=True)
        check(r.returncode == 0, f"sphereocc-run failed: {r.stderr}")
        check(provenance in r.stdout and "not known to be trained" not in r.stdout, f"run output: {r.stdout}")
        ours = np.load(logits)
        check(ours.shape == ref.shape, f"logits {ours.shape} vs {ref.shape}")
        if ours.shape == ref.shape:
            error = float(np.abs(ours - ref).max() / np.abs(ref).max())
            print(f"logits: max |C++ - PyTorch| / max |PyTorch| = {error:.2e}")
            check(error <= 1e-4, f"logits error {error}")
    sys.exit(1 if FAILURES else 0)


if __name__ == "__main__":
    main()
