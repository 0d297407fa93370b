"""End-to-end test of sphereocc-demo: usage: sphereocc_demo_test.py SPHEREOCC_DEMO.

Writes the reference's tiny weights (untrained, seeded), runs the demo on a
synthetic scene and checks:
  - its progress lines, its untrained-weights notice and its files;
  - that a synthetic scene is scored against its complete ground truth
    (gt.npy: a superset of the sweep's voxels, here voxelised independently
    by tools/grid_oracle.py from the demo's points.bin and points.label),
    and the reported mIoU and GeoIoU of both protocols against numpy
    re-implementations (tools/metrics_oracle.py) with an independently typed
    unified-to-Occ3D table and camera mask;
  - that feeding the scene's files back through --image/--points/--labels
    gives the same prediction byte for byte, scored against the sweep's
    voxelised points;
  - that an image of another size is resampled to the network camera, and
    the demo says so;
  - that bad inputs exit 1 naming the problem and bad usage exits 2.
Exits 1 on failure.
"""
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import cli_checks  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path.insert(0, os.path.join(ROOT, "tools"))
import grid_oracle  # noqa: E402
import metrics_oracle  # noqa: E402

CHECKS = cli_checks.Checks(sys.argv[1])
check, run = CHECKS.check, CHECKS.run
# Occ3D ids of empty and unified classes 1..9 (pedestrian, car, bicycle, manmade,
# vegetation, barrier, driveable_surface, sidewalk, others), typed from Occ3D's list.
OCC3D_OF_UNIFIED = np.array([17, 7, 4, 2, 15, 16, 1, 11, 13, 0], dtype=np.uint8)
# The tiny configuration's output grid (extents, lower and upper corner) and
# camera elevation range (tools/reference config.py tiny()).
TINY_GRID = (40, 40, 8), [-20.0, -20.0, -5.0], [20.0, 20.0, 3.0]
TINY_PHI = -0.5, np.pi / 2


def figures(report, protocol):
    """mIoU and GeoIoU of a protocol's section of the report, in percent (NaN for '-')."""
    section = report[report.index(f"{protocol} protocol"):]
    out = []
    for name in ("mIoU", "GeoIoU"):
        value = re.search(rf"^{name} +(\S+)$", section, re.M).group(1)
        out.append(float("nan") if value == "-" else float(value))
    return out


def near(got, want):
    return (np.isnan(got) and np.isnan(want)) or abs(got - 100 * want) <= 0.0051


def write_ppm(path, width, height):
    with open(path, "wb") as f:
        f.write(b"P6\n%d %d\n255\n" % (width, height) + bytes(width * height * 3))


def check_report(out, r, gt):
    """The demo's report in `out` (and its stdout) against numpy's figures for its pred.npy and `gt`."""
    extents, lo, hi = TINY_GRID
    pred = np.load(os.path.join(out, "pred.npy"))
    check(pred.shape == extents and pred.dtype == np.uint8, f"pred.npy is {pred.dtype}{pred.shape}")
    pred = pred.reshape(-1)
    report = open(os.path.join(out, "report.txt")).read()
    check(report.strip() in r.stdout, "the printed report differs from report.txt")

    scores = metrics_oracle.surroundocc_scores(pred, gt, 10)
    _, _, miou, geo = metrics_oracle.surroundocc_figures([scores])
    got = figures(report, "surroundocc")
    print(f"surroundocc: report {got}, numpy {100 * miou:.4f}, {100 * geo:.4f}")
    check(near(got[0], miou) and near(got[1], geo), f"surroundocc: report {got}, numpy {100 * miou}, {100 * geo}")

    voxel = (np.asarray(hi) - np.asarray(lo)) / np.asarray(extents)
    axes = [lo[a] + (np.arange(extents[a]) + 0.5) * voxel[a] for a in range(3)]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    elevation = np.arctan2(z, np.hypot(x, y)).reshape(-1)
    mask = (elevation >= TINY_PHI[0]) & (elevation <= TINY_PHI[1])
    hist = metrics_oracle.occ3d_hist(OCC3D_OF_UNIFIED[pred], OCC3D_OF_UNIFIED[gt], mask)
    _, miou3, _, geo3 = metrics_oracle.occ3d_figures(hist)
    got = figures(report, "occ3d")
    print(f"occ3d: report {got}, numpy {100 * miou3:.4f}, {100 * geo3:.4f}")
    check(near(got[0], miou3) and near(got[1], geo3), f"occ3d: report {got}, numpy {100 * miou3}, {100 * geo3}")


def main():
    with tempfile.TemporaryDirectory() as tmp:
        weights = os.path.join(tmp, "tiny.safetensors")
        subprocess.run([sys.executable, os.path.join(ROOT, "tools/reference/sphereocc_ref/run.py"), "--config", "tiny",
                        "--seed", "7", "--write-weights", weights], check=True, capture_output=True)
        first = os.path.join(tmp, "first")
        r = run("--weights", weights, "--out", first, "--seed", "3", "--category", "rural", "--threads", "2")
        for step in range(1, 6):
            check(f"[{step}/5]" in r.stdout, f"progress line [{step}/5] missing")
        check("not known to be trained" in r.stdout and "UNTRAINED" in r.stdout, "untrained weights not announced")
        scene = os.path.join(first, "scene")
        for name in ("image.png", "classes.png", "points.bin", "points.label", "gt.npy", "scene.json"):
            check(os.path.isfile(os.path.join(scene, name)), f"scene/{name} missing")
        for name in ("gt.npy", "pred.npy", "report.txt", "overlay.png", "bev.png", "csrr_gate.png"):
            check(os.path.isfile(os.path.join(first, name)), f"{name} missing")

        extents, lo, hi = TINY_GRID
        points = np.fromfile(os.path.join(scene, "points.bin"), dtype="<f4").reshape(-1, 4)
        labels = np.fromfile(os.path.join(scene, "points.label"), dtype="<u4").astype(np.uint8)
        sweep_gt = grid_oracle.voxelize(points[:, :3], labels, extents, lo, hi)[0].reshape(-1)
        scene_gt = np.load(os.path.join(first, "gt.npy"))
        check(scene_gt.shape == extents and scene_gt.dtype == np.uint8, f"gt.npy is {scene_gt.dtype}{scene_gt.shape}")
        scene_gt = scene_gt.reshape(-1)
        # The complete ground truth holds the sweep's voxels (all but those of
        # hits on a voxel face, docs/sim.md) and the volumes behind them.
        swept = sweep_gt != 0
        held = np.count_nonzero(scene_gt[swept] != 0)
        print(f"ground truth: {np.count_nonzero(scene_gt)} occupied, {held} of the sweep's {np.count_nonzero(swept)}")
        check(held >= 0.99 * np.count_nonzero(swept) and np.count_nonzero(scene_gt) > np.count_nonzero(swept),
              "gt.npy is not the scene's complete ground truth")
        check_report(first, r, scene_gt)

        second = os.path.join(tmp, "second")
        r = run("--weights", weights, "--out", second, "--image", os.path.join(scene, "image.png"),
                "--points", os.path.join(scene, "points.bin"), "--labels", os.path.join(scene, "points.label"))
        same = open(os.path.join(first, "pred.npy"), "rb").read() == open(os.path.join(second, "pred.npy"), "rb").read()
        check(same, "pred.npy differs between the synthetic run and the same scene read from its files")
        check("voxelised from the LiDAR labels" in r.stdout, "given inputs are not scored against their points")
        check_report(second, r, sweep_gt)

        bad = os.path.join(tmp, "bad")
        os.makedirs(bad)
        small = os.path.join(bad, "small.ppm")
        write_ppm(small, 10, 10)
        r = run("--weights", weights, "--out", bad, "--image", small)
        check("resampled from a 10x10 ERP of [-90.00, 90.00] deg to the network camera 256x64" in r.stdout,
              f"a full-sphere image is not said to be resampled: {r.stdout}")
        run("--weights", weights, "--out", bad, "--range", "full", code=2, contains="--range goes with --image")
        run("--weights", weights, "--out", bad, "--image", small, "--range", "up", code=2, contains="--range needs")
        few = os.path.join(bad, "few.label")
        np.array([1, 2], dtype="<u4").tofile(few)
        image, cloud = os.path.join(scene, "image.png"), os.path.join(scene, "points.bin")
        run("--weights", weights, "--out", bad, "--image", image, "--points", cloud, "--labels", few, code=1,
            contains="2 labels for")
        wrong = os.path.join(bad, "wrong.label")
        np.full(len(points), 12, dtype="<u4").tofile(wrong)
        run("--weights", weights, "--out", bad, "--image", image, "--points", cloud, "--labels", wrong, code=1,
            contains="label 12 of point 0 is not a Spheriverse class")
        run("--weights", os.path.join(bad, "none.safetensors"), "--out", bad, code=1, contains="none.safetensors")
        run("--weights", weights, "--out", bad, "--labels", few, code=2, contains="--labels goes with --points")
        run("--weights", weights, "--out", bad, "--category", "lunar", code=2, contains="--category needs a major category")
        run("--weights", weights, "--out", bad, "--seed", "-1", code=2, contains="--seed needs")
        run("--weights", weights, code=2, contains="--out is required")
        run("--weights", weights, "--out", bad, "--seed", "1", "--seed", "2", code=2, contains="--seed is given twice")
        run("--weights", weights, "--out", bad, "--threads", "inf", code=2, contains="--threads needs a whole number")
        CHECKS.help_and_version(options=("--weights W.safetensors", "--out DIR", "--seed N", "--category C",
                                         "--image PANO", "--range", "--points FILE", "--labels FILE", "--threads N",
                                         "--precision"))
        # The InternImage backbone, its preset named by --config.
        ii = os.path.join(tmp, "tiny_sphereocc.safetensors")
        subprocess.run([sys.executable, os.path.join(ROOT, "tools/reference/sphereocc_ref/run.py"), "--config",
                        "tiny_sphereocc", "--seed", "7", "--write-weights", ii], check=True, capture_output=True)
        r = run("--weights", ii, "--config", "tiny_sphereocc", "--out", os.path.join(tmp, "ii"), "--threads", "2")
        check("InternImage (channels 16, depths 1-1-2-1)" in r.stdout, f"backbone not named: {r.stdout}")
        run("--weights", ii, "--config", "tiny", "--out", bad, code=1, contains="tiny_sphereocc.safetensors")
        run("--weights", weights, "--out", bad, "--image", image, "--seed", "2", code=2, contains="do not go with")
    CHECKS.finish()


if __name__ == "__main__":
    main()
