"""End-to-end test of sphereocc-eval --protocol rayiou: usage: rayiou_eval_test.py SPHEREOCC_EVAL.

Writes an Occ3D-style directory (gts/<scene>/<token>/labels.npz, predictions
<token>.npz / .npy) and a pose file of two scenes from a fixed seed, runs the
program whole and in shards, and checks:
  - RayIoU, RayIoU@1/2/4 and the per-class figures against
    tools/metrics_rayiou.py's numpy re-implementation of SparseOcc (1e-9);
  - that merging shard reports gives the single run's report byte for byte;
  - that bad inputs (a frame without a pose, a NaN pose, an invalid label)
    fail with exit code 1 naming the file, and bad usage with exit code 2.
"""
import json
import math
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import cli_checks  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import metrics_rayiou as oracle  # noqa: E402

CHECKS = cli_checks.Checks(sys.argv[1])
check, run = CHECKS.check, CHECKS.run
EXTENTS = (200, 200, 16)
FREE = 17


def close(got, want):
    if np.isnan(want):
        return got is None
    return got is not None and abs(got - 100 * want) <= 1e-9 * 100


def write_case(root, rng):
    """Two scenes of 2 and 3 frames; returns frames (key, gt, pred) and the pose records."""
    gt_dir, pred_dir = os.path.join(root, "gts"), os.path.join(root, "preds")
    os.makedirs(pred_dir)
    frames, poses = [], []
    lidar = oracle.yaw_pose(0.9858, 0.0, 1.8402, 0.0)
    for scene, count in (("scene-0001", 2), ("scene-0002", 3)):
        for f in range(count):
            token = f"{scene[-1]}tok{f}"
            ego = oracle.yaw_pose(3.0 * f, 0.5 * f, 0.1 * f, 0.05 * f + (1.0 if scene.endswith("2") else 0.0))
            poses.append({"key": token, "scene": scene, "timestamp": 500000 * f,
                          "ego_to_global": ego.tolist(), "lidar_to_ego": lidar.tolist()})
            gt = np.full(EXTENTS, FREE, np.uint8)
            gt[:, :, :2] = 11  # driveable surface
            for _ in range(30):
                lo = rng.integers([0, 0, 2], [190, 190, 8])
                gt[lo[0]:lo[0] + rng.integers(2, 10), lo[1]:lo[1] + rng.integers(2, 10), lo[2]:lo[2] + 6] = \
                    rng.integers(0, 17)
            pred = np.roll(gt, tuple(rng.integers(-1, 2, 3)), axis=(0, 1, 2))
            flip = rng.random(EXTENTS) < 0.02
            pred[flip] = rng.integers(0, 18, int(flip.sum()))
            os.makedirs(os.path.join(gt_dir, scene, token))
            np.savez_compressed(os.path.join(gt_dir, scene, token, "labels.npz"), semantics=gt,
                                mask_lidar=np.ones(EXTENTS, np.uint8), mask_camera=np.zeros(EXTENTS, np.uint8))
            if f % 2:
                np.savez(os.path.join(pred_dir, token + ".npz"), semantics=pred)
            else:
                np.save(os.path.join(pred_dir, token + ".npy"), pred)
            frames.append((token, scene, gt, pred))
    path = os.path.join(root, "poses.json")
    with open(path, "w") as f:
        json.dump({"format": "sphereocc-ego-poses", "version": 1, "frames": poses}, f)
    return gt_dir, pred_dir, path, frames, poses


def expected(frames, poses):
    lo, hi = oracle.OCC3D_RANGE
    rays = oracle.lidar_rays()
    gt_c, pred_c, tp_c = np.zeros(18, np.int64), np.zeros(18, np.int64), np.zeros((3, 18), np.int64)
    for token, scene, gt, pred in frames:
        members = [p for p in poses if p["scene"] == scene]
        ref = [p["key"] for p in members].index(token)
        origins = oracle.temporal_origins([(np.array(p["ego_to_global"]), np.array(p["lidar_to_ego"]))
                                           for p in members], ref, lo, hi)
        c = oracle.frame_counts(oracle.cast(gt, FREE, origins, rays, lo, 0.4),
                                oracle.cast(pred, FREE, origins, rays, lo, 0.4), FREE, 18)
        gt_c, pred_c, tp_c = gt_c + c[0], pred_c + c[1], tp_c + c[2]
    return oracle.figures(gt_c, pred_c, tp_c, list(range(17)))


def main():
    with tempfile.TemporaryDirectory() as root:
        seed = 21
        print(f"rayiou case, seed {seed}")
        gt_dir, pred_dir, poses_path, frames, poses = write_case(root, np.random.default_rng(seed))
        out = os.path.join(root, "rayiou.json")
        r = run("--protocol", "rayiou", "--gt", gt_dir, "--pred", pred_dir, "--poses", poses_path, "--json", out,
                "--threads", "2")
        check("RayIoU" in r.stdout, "the table names RayIoU")
        report = json.load(open(out))
        iou, rayiou, at = expected(frames, poses)
        check(report["frames"] == 5, f"frames {report['frames']}")
        check(close(report["rayiou"], rayiou), f"RayIoU {report['rayiou']} vs {100 * rayiou}")
        for t in range(3):
            check(close(report["rayiou_at"][t], at[t]), f"RayIoU@{[1, 2, 4][t]} {report['rayiou_at'][t]}")
            for c in range(17):
                check(close(report["iou"][t][c], iou[t][c]), f"IoU of class {c} at threshold {t}")

        shards = []
        for k in (1, 2, 3):
            shards.append(os.path.join(root, f"shard{k}.json"))
            run("--protocol", "rayiou", "--gt", gt_dir, "--pred", pred_dir, "--poses", poses_path, "--quiet",
                "--shard", f"{k}/3", "--json", shards[-1])
        merged = os.path.join(root, "merged.json")
        run("merge", "--json", merged, *reversed(shards))
        check(open(merged).read() == open(out).read(), "merged shards differ from the single run")
        run("merge", "--json", merged, out, os.path.join(root, "missing.json"), code=1, contains="missing.json")

        bad = os.path.join(root, "bad_poses.json")
        doc = json.load(open(poses_path))
        doc["frames"] = doc["frames"][1:]
        json.dump(doc, open(bad, "w"))
        run("--protocol", "rayiou", "--gt", gt_dir, "--pred", pred_dir, "--poses", bad, code=1,
            contains="no ego pose for frame '1tok0'")
        doc = json.load(open(poses_path))
        doc["frames"][2]["ego_to_global"][0][3] = math.nan
        open(bad, "w").write(json.dumps(doc))  # NaN, as Python writes it
        run("--protocol", "rayiou", "--gt", gt_dir, "--pred", pred_dir, "--poses", bad, code=1, contains="bad_poses.json")
        token, scene, gt, pred = frames[0]
        pred = pred.copy()
        pred[3, 4, 5] = 40
        np.save(os.path.join(pred_dir, token + ".npy"), pred)
        run("--protocol", "rayiou", "--gt", gt_dir, "--pred", pred_dir, "--poses", poses_path, code=1,
            contains="voxel (3, 4, 5) has label 40")
        run("--protocol", "rayiou", "--gt", gt_dir, "--pred", pred_dir, code=2, contains="needs --poses")
        run("--protocol", "rayiou", "--gt", gt_dir, "--pred", pred_dir, "--poses", poses_path, "--labels", "kitti",
            code=2, contains="--labels")
    CHECKS.finish()


if __name__ == "__main__":
    main()
