"""End-to-end test of sphereocc-sim: files read with numpy (and PIL for the
PNGs), LiDAR points projected with docs/spec.md §1's formulas in numpy land on pixels
of their own class, same seed → same bytes, usage errors exit 2, --help and
--version exit 0.

Usage: sphereocc_sim_test.py PATH/TO/sphereocc-sim
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
from PIL import Image

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import cli_checks  # noqa: E402

sim = sys.argv[1]
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAILED:", message)


def run(*args):
    return subprocess.run([sim, *args], capture_output=True, text=True)


with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "a")
    r = run("--out", out, "--seed", "3", "--category", "rural", "--width", "624", "--height", "128")
    check(r.returncode == 0, f"good arguments exit 0, got {r.returncode}: {r.stderr}")
    meta = json.load(open(os.path.join(out, "scene.json")))
    check(meta["format"] == "sphereocc-sim-frame" and meta["seed"] == 3 and meta["category"] == "rural",
          "scene.json names the frame")
    image = np.asarray(Image.open(os.path.join(out, "image.png")))
    classes = np.asarray(Image.open(os.path.join(out, "classes.png")))
    check(image.shape == (128, 624, 3), f"image shape {image.shape}")
    check(classes.shape == (128, 624) and classes.max() <= 9, "class image shape and ids")
    points = np.fromfile(os.path.join(out, "points.bin"), dtype="<f4").reshape(-1, 4)
    labels = np.fromfile(os.path.join(out, "points.label"), dtype="<u4")
    check(len(points) == len(labels) == meta["lidar"]["points"], "one label per point")
    check(len(points) + meta["lidar"]["misses"] == 128 * 1800, "points + misses = rays")
    check(set(np.unique(labels)) <= set(range(1, 10)), "labels are unified classes")
    gt = np.load(os.path.join(out, "gt.npy"))
    check(gt.dtype == np.int64 and gt.ndim == 2 and gt.shape[1] == 4, f"gt.npy is int64 (N, 4), got {gt.dtype} {gt.shape}")
    check((gt[:, :3] >= 0).all() and (gt[:, 0] < 200).all() and (gt[:, 1] < 200).all() and (gt[:, 2] < 16).all(),
          "gt voxel indices inside 200 x 200 x 16")
    # The ground truth is the majority vote of the points in each voxel (numpy oracle).
    p = points[:, :3].astype(np.float64)
    idx = np.floor((p - np.array([-50.0, -50.0, -5.0])) / 0.5).astype(np.int64)
    inside = ((idx >= 0) & (idx < np.array([200, 200, 16]))).all(axis=1)
    flat = (idx[inside, 0] * 200 + idx[inside, 1]) * 16 + idx[inside, 2]
    counts = np.zeros((200 * 200 * 16, 10), dtype=np.int64)
    np.add.at(counts, (flat, labels[inside].astype(np.int64)), 1)
    occupied = counts.sum(axis=1) > 0
    vote = counts.argmax(axis=1)  # ties → the smaller id, as docs/spec.md §3
    dense = np.zeros(200 * 200 * 16, dtype=np.int64)
    dense[(gt[:, 0] * 200 + gt[:, 1]) * 16 + gt[:, 2]] = gt[:, 3]
    check(np.array_equal(dense[occupied], vote[occupied]) and (dense[~occupied] == 0).all(),
          "gt.npy equals the numpy majority vote")
    # docs/spec.md §1 in numpy: u = (θ + π) / 2π · W, v = (φmax − φ) / (φmax − φmin) · H.
    theta = np.arctan2(p[:, 1], p[:, 0])
    phi = np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1]))
    u = (theta + np.pi) / (2 * np.pi) * 624
    v = (np.pi / 2 - phi) / (np.pi / 2 + 0.815) * 128
    j = np.floor(u).astype(np.int64) % 624
    i = np.floor(v).astype(np.int64)
    ok = (i >= 1) & (i < 127)
    same = np.ones(len(points), dtype=bool)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            same &= classes[np.clip(i + di, 0, 127), (j + dj) % 624] == classes[np.clip(i, 0, 127), j]
    interior = ok & same
    agree = (classes[np.clip(i, 0, 127), j] == labels)[interior].mean()
    check(interior.sum() > len(points) // 2 and agree >= 0.99, f"points on pixels of their class: {agree:.4f}")
    print(f"projection agreement {agree:.5f} over {interior.sum()} interior points of {len(points)}")

    again = os.path.join(tmp, "b")
    r = run("--out", again, "--seed", "3", "--category", "rural", "--width", "624", "--height", "128",
            "--threads", "1", "--quiet")
    check(r.returncode == 0 and r.stdout == "", "--quiet prints nothing")
    for name in ["image.png", "classes.png", "points.bin", "points.label", "gt.npy", "scene.json"]:
        check(open(os.path.join(out, name), "rb").read() == open(os.path.join(again, name), "rb").read(),
              f"{name}: same seed, same bytes")

    for args, needle in [
        ([], "--out is required"),
        (["--out", out, "--category", "suburb"], "--category needs a major category"),
        (["--out", out, "--seed", "-1"], "--seed needs a whole number"),
        (["--out", out, "--width", "0"], "--width needs a whole number"),
        (["--out", out, "--height", "12x"], "--height needs a whole number"),
        (["--out", out, "--beams", "4294967297"], "--beams needs a whole number in [1, 4096]"),
        (["--out", out, "--threads", "1025"], "--threads needs a whole number in [1, 1024]"),
        (["--out", out, "--threads", "0"], "--threads needs a whole number in [1, 1024]"),
        (["--out", out, "--fov", "400,50"], "--fov needs"),
        (["--out", out, "--fov", "180"], "--fov needs H,V"),
        (["--out", out, "--azimuth-step", "0.7"], "divide 360"),
        (["--out", out, "--max-range", "nan"], "--max-range"),
        (["--out", out, "--frobnicate"], "unknown argument"),
        (["--out"], "--out needs a value"),
        (["--out", out, "--seed", "1", "--seed", "2"], "--seed is given twice"),
        (["--out", out, "--max-range", "inf"], "--max-range needs a number > 0, got 'inf'"),
        (["--out", out, "--azimuth-step", "-0.2"], "--azimuth-step needs a number in (0, 360]"),
        (["--out", out, "--max-memory", "0"], "--max-memory needs a number in (0, 1e+06]"),
    ]:
        r = run(*args)
        check(r.returncode == 2 and needle in r.stderr and "usage:" in r.stderr,
              f"{args}: exit 2 with '{needle}', got {r.returncode}: {r.stderr.strip()}")
    # Sizes past the memory limit fail before anything is allocated.
    r = run("--out", out, "--width", "32768", "--height", "32768", "--beams", "4096", "--azimuth-step", "0.001")
    check(r.returncode == 1 and "more than the limit" in r.stderr, f"absurd sizes: exit 1, got {r.returncode}: {r.stderr}")
    r = run("--out", out, "--width", "64", "--height", "16", "--beams", "4", "--max-memory", "0.00001")
    check(r.returncode == 1 and "more than the limit of 0.000010 GiB" in r.stderr,
          f"--max-memory: exit 1, got {r.returncode}: {r.stderr}")
    blocker = os.path.join(tmp, "file")
    open(blocker, "w").write("x")
    r = run("--out", os.path.join(blocker, "sub"), "--width", "64", "--height", "16", "--beams", "4")
    check(r.returncode == 1 and blocker in r.stderr, f"unwritable output exits 1 naming it: {r.stderr.strip()}")

    help_checks = cli_checks.Checks(sim)
    help_checks.help_and_version(options=("--out DIR", "--seed N", "--category", "--fov H,V", "--threads N", "--max-memory GIB", "--quiet"))
    failures += help_checks.failures

sys.exit(1 if failures else 0)
