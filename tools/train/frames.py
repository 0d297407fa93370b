"""Training and held-out frames, generated on the fly by sphereocc-sim.

A frame is identified by (seed, category). The training range is the seeds
TRAIN_SEED_BASE + i (i = 0, 1, ...), category CATEGORIES[i mod 5]; the
held-out range is HELDOUT_SEED_BASE + j, category CATEGORIES[j mod 5]. The
ranges never meet for i < HELDOUT_SEED_BASE - TRAIN_SEED_BASE (10^6 frames).
Each frame is rendered at the network's input size into a temporary
directory and read back: image.png (uint8 RGB) and gt_complete.npy (SurroundOcc
sparse rows [i, j, k, label] on the 200 x 200 x 16 grid of docs/spec.md §3),
turned into a dense uint8 label volume (0 = empty).
"""
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "reference"))
from sphereocc_ref import images  # noqa: E402

CATEGORIES = ("urban", "expressway", "functional", "structural", "rural")
TRAIN_SEED_BASE = 1_000_000
HELDOUT_SEED_BASE = 2_000_000
GRID = (200, 200, 16)


def training_frame(i):
    """Returns: (seed, category) of training frame i >= 0."""
    return TRAIN_SEED_BASE + i, CATEGORIES[i % len(CATEGORIES)]


def heldout_frame(j):
    """Returns: (seed, category) of held-out frame j >= 0."""
    return HELDOUT_SEED_BASE + j, CATEGORIES[j % len(CATEGORIES)]


def dense_labels(rows, shape=GRID):
    """Returns: the (X, Y, Z) uint8 volume of sparse rows [i, j, k, label] (0 elsewhere).

    Raises ValueError for rows that are not (N, 4) or index outside `shape`,
    or labels outside [0, 255].
    """
    rows = np.asarray(rows)
    if rows.ndim != 2 or rows.shape[1] != 4:
        raise ValueError(f"ground truth rows have shape {rows.shape}, expected (N, 4)")
    idx, labels = rows[:, :3], rows[:, 3]
    if (idx < 0).any() or (idx >= np.asarray(shape)).any() or (labels < 0).any() or (labels > 255).any():
        raise ValueError("ground truth rows out of the grid or label range")
    volume = np.zeros(shape, np.uint8)
    volume[idx[:, 0], idx[:, 1], idx[:, 2]] = labels
    return volume


def render(sim, seed, category, width, height, out_dir):
    """Runs sphereocc-sim for one frame into out_dir (one thread: frames are deterministic)."""
    subprocess.run([sim, "--out", out_dir, "--seed", str(seed), "--category", category, "--width", str(width),
                    "--height", str(height), "--threads", "1", "--quiet"], check=True, stdout=subprocess.DEVNULL)


def load_frame(sim, seed, category, width, height):
    """Returns: (image uint8 H x W x 3, gt sparse rows int64 (N, 4)) of one generated frame."""
    with tempfile.TemporaryDirectory(prefix="sphereocc-train-") as d:
        render(sim, seed, category, width, height, d)
        image = images.read_image(os.path.join(d, "image.png"))
        rows = np.load(os.path.join(d, "gt_complete.npy"))
    return image, rows
