"""numpy oracle of RayIoU (metrics/ray_casting.hpp, temporal_origins.hpp,
rayiou_accumulator.hpp).

An independent numpy re-implementation of MCG-NJU/SparseOcc's RayIoU:
  lidar_rays       loaders/ray_metrics.py generate_lidar_rays (float32);
  temporal_origins loaders/ego_pose_dataset.py EgoPoseDataset.__getitem__
                   (np.linalg.inv of the global-from-lidar pose, the
                   float32 lidar-frame position, the |x|, |y| box, thinning
                   to 8 with np.round(np.linspace(...)));
  cast             process_one_sample with lib/dvr/dvr.cu render_forward
                   (test phase) vectorised over rays: float32 render
                   coordinates, the voxel traversal with its tie order and
                   MAX_STEP, first occupied voxel, exit distance times the
                   voxel size in float32;
  frame_counts / figures  main_rayiou's valid rays (GT hit not free) and
                   calc_rayiou (per-class IoU at 1, 2, 4 m, nanmean).
Run as a script it builds a case from --seed and emits its inputs and the
expected per-ray hits, counts and figures for tests/metrics/rayiou_test.cpp.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oracle_io import emit, end  # noqa: E402

THRESHOLDS = [1, 2, 4]
MAX_STEP = 1000
OCC3D_RANGE = ([-40.0, -40.0, -1.0], [40.0, 40.0, 5.4])
SURROUNDOCC_RANGE = ([-50.0, -50.0, -5.0], [50.0, 50.0, 3.0])


def lidar_rays():
    pitch = [-(math.pi / 2 - math.atan(k + 1)) for k in range(10)]
    while pitch[-1] < 0.21:
        pitch.append(pitch[-1] + (pitch[-1] - pitch[-2]))
    p = np.repeat(np.array(pitch), 360)
    az = np.deg2rad(np.tile(np.arange(360), len(pitch)))
    return np.stack([np.cos(p) * np.cos(az), np.cos(p) * np.sin(az), np.sin(p)], 1).astype(np.float32)


def temporal_origins(scene, ref, grid_min, grid_max, margin=1.0, max_origins=8):
    """scene: list of (ego_to_global, lidar_to_ego) in time order; ref: index."""
    g_ref, l_ref = scene[ref]
    ref_lidar_from_global = np.linalg.inv(g_ref @ l_ref)
    out = []
    for i, (g, l) in enumerate(scene):
        if i == ref:
            o = np.zeros(3, np.float32)
        else:
            o = np.array((ref_lidar_from_global @ (g @ l))[:3, 3], dtype=np.float32)
        pad = np.ones(4)
        pad[:3] = o
        o = l_ref[:3] @ pad
        if grid_min[0] + margin < o[0] < grid_max[0] - margin and grid_min[1] + margin < o[1] < grid_max[1] - margin:
            out.append(o)
    if len(out) > max_origins:
        idx = np.round(np.linspace(0, len(out) - 1, max_origins)).astype(np.int64)
        out = [out[i] for i in idx]
    return np.array(out, dtype=np.float64).reshape(-1, 3)


def cast(volume, free, origins, rays, grid_min, voxel):
    """Hits of every (origin, ray), origin-major: labels uint8, depths float32."""
    X, Y, Z = volume.shape
    ext = np.array([X, Y, Z])
    vox = np.float64(np.float32(voxel))
    off = np.asarray(grid_min, np.float32).astype(np.float64)
    T, R = len(origins), len(rays)
    o = np.asarray(origins, np.float64)[:, None, :]
    og = np.broadcast_to(((o - off) / vox).astype(np.float32), (T, R, 3)).reshape(-1, 3).astype(np.float64)
    eg = (((rays[None].astype(np.float64) + o) - off) / vox).astype(np.float32).reshape(-1, 3).astype(np.float64)
    r = eg - og
    length = np.sqrt(r[:, 0] * r[:, 0] + r[:, 1] * r[:, 1] + r[:, 2] * r[:, 2])
    n = T * R
    labels = np.full(n, volume[0, 0, 0], np.uint8)
    depth = np.full(n, np.float32(-1) * np.float32(voxel), np.float32)
    finite = np.isfinite(og).all(1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        d = r / length[:, None]
        at = np.where(np.isfinite(og), og, 0).astype(np.int64)
        step = np.where(d >= 0, 1, -1)
        boundary = (at + (step > 0)).astype(np.float64)
        tmax = np.where(d != 0, (boundary - og) / d, np.finfo(np.float64).max)
        tdelta = np.where(d != 0, step / d, np.finfo(np.float64).max)
    active = np.nonzero(finite)[0]
    flat_volume = volume.reshape(-1)
    at, step, tmax, tdelta = at[active], step[active], tmax[active], tdelta[active]
    was_inside = np.zeros(len(active), bool)
    last = np.zeros(len(active), np.int64)
    last_exit = np.zeros(len(active))
    for _ in range(MAX_STEP + 1):
        if len(active) == 0:
            break
        inside = ((at >= 0) & (at < ext)).all(1)
        left = ~inside & was_inside  # left the grid: the last voxel visited inside
        labels[active[left]] = flat_volume[last[left]]
        depth[active[left]] = last_exit[left].astype(np.float32) * np.float32(voxel)
        # Outside and moving away on some axis: it never enters (initial values).
        away = (~was_inside & (((at < 0) & (step < 0)) | ((at >= ext) & (step > 0))).any(1))
        keep = ~left & ~away
        active, at, step, tmax, tdelta = active[keep], at[keep], step[keep], tmax[keep], tdelta[keep]
        was_inside, last, last_exit, inside = was_inside[keep], last[keep], last_exit[keep], inside[keep]
        axis = np.where(tmax[:, 0] < tmax[:, 1], np.where(tmax[:, 0] < tmax[:, 2], 0, 2),
                        np.where(tmax[:, 1] < tmax[:, 2], 1, 2))
        rows = np.arange(len(active))
        exit_d = tmax[rows, axis]
        flat = np.where(inside, (at[:, 0] * Y + at[:, 1]) * Z + at[:, 2], 0)
        voxel_label = np.where(inside, flat_volume[flat], free)
        at[rows, axis] += step[rows, axis]
        tmax[rows, axis] += tdelta[rows, axis]
        last = np.where(inside, flat, last)
        last_exit = np.where(inside, exit_d, last_exit)
        was_inside |= inside
        hit = inside & (voxel_label != free)
        labels[active[hit]] = voxel_label[hit]
        depth[active[hit]] = np.float32(exit_d[hit]) * np.float32(voxel)
        done = ~hit
        active, at, step, tmax, tdelta = active[done], at[done], step[done], tmax[done], tdelta[done]
        was_inside, last, last_exit = was_inside[done], last[done], last_exit[done]
    # Rays stopped by the step limit: the last voxel visited inside the grid.
    labels[active[was_inside]] = flat_volume[last[was_inside]]
    depth[active[was_inside]] = last_exit[was_inside].astype(np.float32) * np.float32(voxel)
    return labels, depth


def frame_counts(gt_hits, pred_hits, free, num_labels):
    """main_rayiou's valid rays and calc_rayiou's per-frame counts."""
    gl, gd = gt_hits
    pl, pd = pred_hits
    valid = gl.astype(np.int32) != free
    gl, gd, pl, pd = gl[valid], gd[valid], pl[valid], pd[valid]
    gt = np.array([(gl == c).sum() for c in range(num_labels)], np.int64)
    pred = np.array([(pl == c).sum() for c in range(num_labels)], np.int64)
    l1 = np.abs(pd - gd)
    tp = np.array([[((gl == c) & (pl == c) & (l1 < t)).sum() for c in range(num_labels)] for t in THRESHOLDS],
                  np.int64)
    return gt, pred, tp, int(valid.sum())


def figures(gt, pred, tp, classes):
    with np.errstate(divide="ignore", invalid="ignore"):
        iou = (tp / (gt + pred - tp))[:, classes]
        return iou, np.nanmean(iou), np.nanmean(iou, axis=1)


def protocol(name, num_classes):
    if name == "occ3d":
        return 17, 18, list(range(17))
    return 0, num_classes + 1, list(range(1, num_classes + 1))


# --- cases -------------------------------------------------------------------

def world_labels(points, objects, ground_label, ground_z):
    """Labels of world points: the last object containing the point, else ground below ground_z, else free."""
    lab = np.where(points[..., 2] < ground_z, ground_label, -1)
    for lo, hi, label in objects:
        inside = ((points >= lo) & (points < hi)).all(-1)
        lab = np.where(inside, label, lab)
    return lab


def voxel_centres(extents, grid_min, voxel):
    idx = np.stack(np.meshgrid(*[np.arange(e) for e in extents], indexing="ij"), -1)
    return np.asarray(grid_min) + (idx + 0.5) * voxel


def yaw_pose(x, y, z, yaw):
    m = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    m[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    m[:3, 3] = [x, y, z]
    return m


def sequence_case(rng, args, free, num_labels, classes, chosen):
    """Scenes seen from ego poses along a path; GT voxelised from the world, predictions perturbed."""
    lo, hi = (OCC3D_RANGE if args.grid == "occ3d" else SURROUNDOCC_RANGE)
    extents = args.extents
    voxel = (hi[0] - lo[0]) / extents[0]
    hi = [lo[a] + extents[a] * voxel for a in range(3)]
    centres = voxel_centres(extents, lo, voxel)
    cls = np.array(classes)
    frames, poses = [], []
    for scene in range(args.scenes):
        objects = []
        for _ in range(25):
            c = rng.uniform([-60, -60, lo[2]], [100, 60, lo[2] + 1])
            size = rng.uniform([1, 1, 1], [8, 8, 6])
            objects.append((c, c + size, int(rng.choice(cls[cls != classes[-1]]))))
        ground_z = lo[2] + 1.0
        lidar = yaw_pose(0.9858, 0.0, 1.8402, 0.0)  # nuScenes' LIDAR_TOP, roughly
        heading = rng.uniform(-0.2, 0.2)
        x = y = 0.0
        for f in range(args.frames):
            ego = yaw_pose(x + 500 * scene, y, 0.3 * f * 0.05, heading)
            poses.append({"key": f"s{scene}f{f:02d}", "scene": f"scene-{scene}", "timestamp": 1000000 * f + 17,
                          "ego_to_global": ego.tolist(), "lidar_to_ego": lidar.tolist()})
            if len(poses) - 1 not in chosen:
                frames.append(None)
            else:
                frames.append(voxelise(rng, centres, ego, scene, objects, classes, free, ground_z))
            x += 2.5 * math.cos(heading)
            y += 2.5 * math.sin(heading)
            heading += rng.uniform(-0.1, 0.1)
    return lo, hi, extents, voxel, frames, poses


def voxelise(rng, centres, ego, scene, objects, classes, free, ground_z):
    """The GT of a frame from its ego pose and a perturbed prediction."""
    world = centres @ ego[:3, :3].T + ego[:3, 3]
    gt = world_labels(world - [500 * scene, 0, 0], objects, classes[-1], ground_z)
    gt = np.where(gt < 0, free, gt).astype(np.uint8)
    pred = gt.copy()
    shift = rng.integers(-1, 2, size=3)
    pred = np.roll(pred, shift, axis=(0, 1, 2))
    flip = rng.random(pred.shape) < 0.02
    pred[flip] = rng.choice(np.array(classes + [free]), size=int(flip.sum()))
    return gt, pred


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--case", choices=["rays", "wall", "random", "sequence", "far"], required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--protocol", choices=["occ3d", "surroundocc"], default="occ3d")
    parser.add_argument("--classes", type=int, default=9)
    parser.add_argument("--grid", choices=["occ3d", "surroundocc"], default="occ3d")
    parser.add_argument("--extents", type=int, nargs=3, default=[200, 200, 16])
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--scenes", type=int, default=1)
    parser.add_argument("--poses", help="sequence: write the pose file here")
    parser.add_argument("--cast", type=int, nargs="*", help="sequence: the frames to evaluate (default all)")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    free, num_labels, classes = protocol(args.protocol, args.classes)
    rays = lidar_rays()

    if args.case == "rays":
        emit("rays", rays)
        end()
        return

    if args.case == "sequence":
        chosen = args.cast if args.cast is not None else range(args.scenes * args.frames)
        lo, hi, extents, voxel, frames, poses = sequence_case(rng, args, free, num_labels, classes, set(chosen))
        with open(args.poses, "w") as f:
            json.dump({"format": "sphereocc-ego-poses", "version": 1, "frames": poses}, f)
        by_scene = {}
        for i, p in enumerate(poses):
            by_scene.setdefault(p["scene"], []).append(i)
        origins = []
        for i, p in enumerate(poses):
            members = by_scene[p["scene"]]
            scene = [(np.array(poses[j]["ego_to_global"]), np.array(poses[j]["lidar_to_ego"])) for j in members]
            origins.append(temporal_origins(scene, members.index(i), lo, hi))
            emit(f"all_origins{i}", origins[-1])
        emit("cast", np.array(list(chosen), np.int64))
        frames = [frames[i] for i in chosen]
        origins = [origins[i] for i in chosen]
    else:
        lo, hi = OCC3D_RANGE if args.grid == "occ3d" else SURROUNDOCC_RANGE
        extents = args.extents
        voxel = (hi[0] - lo[0]) / extents[0]
        lo = list(lo)
        if args.case == "wall":
            # A wall of class classes[0] filling the plane x in [x0, x0 + voxel) of the grid.
            gt = np.full(extents, free, np.uint8)
            i0 = int(rng.integers(extents[0] // 2 + 3, extents[0] - 2))
            gt[i0] = classes[0]
            pred = np.full(extents, free, np.uint8)  # a prediction that misses everything
            pred[min(i0 + 2, extents[0] - 1)] = classes[0]
            frames = [(gt, pred), (gt, np.full(extents, free, np.uint8))]
            o = [[lo[0] + (extents[0] // 2 + 0.5) * voxel, lo[1] + (extents[1] // 2 + 0.5) * voxel,
                  lo[2] + (extents[2] // 2 + 0.5) * voxel]]
            origins = [np.array(o), np.array(o)]
            emit("wall_index", np.array([i0], np.int64))
        elif args.case == "random":
            frames, origins = [], []
            for _ in range(args.frames):
                gt = np.where(rng.random(extents) < 0.05, rng.choice(classes + [255], size=extents), free)
                pred = np.where(rng.random(extents) < 0.05, rng.choice(classes + [255], size=extents), free)
                frames.append((gt.astype(np.uint8), pred.astype(np.uint8)))
                t = int(rng.integers(1, 9))
                origins.append(rng.uniform(np.array(lo) + 1, np.array(lo) + np.array(extents) * voxel - 1, (t, 3)))
        else:  # far: origins outside the grid, near it, beyond the step limit, on its faces
            gt = np.where(rng.random(extents) < 0.03, rng.choice(classes, size=extents), free).astype(np.uint8)
            gt[0, 0, 0] = classes[1]
            pred = np.where(rng.random(extents) < 0.03, rng.choice(classes, size=extents), free).astype(np.uint8)
            frames = [(gt, pred)]
            top = lo[2] + extents[2] * voxel
            origins = [np.array([[0.1, 0.2, top + 3.0], [0.1, -0.3, lo[2] - 2.0], [-0.5, 0.7, top + 1001.5 * voxel],
                                 [lo[0] - 3.0, 0.5, lo[2] + 1.0],
                                 [lo[0], lo[1], lo[2]], [0.3, 0.1, 1e30]])]

    emit("meta", np.array([len(frames), free, num_labels], np.int64))
    emit("grid", np.array(list(lo) + [lo[a] + extents[a] * voxel for a in range(3)], np.float64))
    emit("extents", np.array(extents, np.int64))
    total_gt = np.zeros(num_labels, np.int64)
    total_pred = np.zeros(num_labels, np.int64)
    total_tp = np.zeros((3, num_labels), np.int64)
    valid_rays = 0
    for f, ((gt, pred), o) in enumerate(zip(frames, origins)):
        g = cast(gt, free, o, rays, lo, voxel)
        p = cast(pred, free, o, rays, lo, voxel)
        emit(f"gt{f}", gt)
        emit(f"pred{f}", pred)
        emit(f"origins{f}", np.asarray(o, np.float64).reshape(-1, 3))
        if f == 0 or args.case != "sequence":
            emit(f"gt_label{f}", g[0])
            emit(f"gt_depth{f}", g[1])
            emit(f"pred_label{f}", p[0])
            emit(f"pred_depth{f}", p[1])
        c = frame_counts(g, p, free, num_labels)
        total_gt += c[0]
        total_pred += c[1]
        total_tp += c[2]
        valid_rays += c[3]
    iou, rayiou, at = figures(total_gt, total_pred, total_tp, classes)
    emit("gt_count", total_gt)
    emit("pred_count", total_pred)
    emit("tp_count", total_tp)
    emit("valid_rays", np.array([valid_rays], np.int64))
    emit("iou", iou)
    emit("rayiou", np.array([rayiou]))
    emit("rayiou_at", at)
    end()


if __name__ == "__main__":
    main()
