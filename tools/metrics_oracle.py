"""numpy oracle of the occupancy metrics (metrics/*.hpp, docs/spec.md §5).

Independent numpy re-implementations of the two upstream algorithms:
  surroundocc_scores / surroundocc_figures: SurroundOcc's LoadOccupancy
      (label 0 -> 255), gt_to_voxel, evaluation_semantic (per-frame
      [TP, GT, P] per class, slot 0 = geometry) and the dataset's evaluate
      (mean over frames, TP / (GT + P - TP), np.mean over classes 1..C);
  occ3d_hist / occ3d_figures: Occ3D's Metric_mIoU (np.bincount confusion of
      the camera-masked voxels with GT < 18, per_class_iu, np.nanmean over
      classes 0..16) plus our GeoIoU (occupied = label != 17).
Run as a script it generates frames from --seed (random or structured
volumes), evaluates them overall and per partition (azimuth sectors from
np.arctan2 of the voxel centres, layer groups, reduced-FoV regions, scenes),
and emits inputs and expected figures for tests/metrics/*_test.cpp. The
figures are fractions; "miou" is the upstream mean, "nanmiou" the nanmean.
--protocol bev: BEV mapping IoU of random multi-label maps, and the BEV masks
of a unified occupancy volume.
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oracle_io import emit, end  # noqa: E402

SCENE_CATEGORY = np.array([1, 1, 2, 2, 3, 3, 4, 4, 4, 5, 5, 5, 5])  # of fine scenes 1..13
SURROUNDOCC_RANGE = ([-50.0, -50.0, -5.0], [50.0, 50.0, 3.0])


def load_occupancy(rows):
    """SurroundOcc's LoadOccupancy: float32 rows, label 0 means ignore."""
    occ = rows.astype(np.float32)
    occ[..., 3][occ[..., 3] == 0] = 255
    return occ


def gt_to_voxel(gt, occ_size):
    voxel = np.zeros(occ_size)
    voxel[gt[:, 0].astype(np.int64), gt[:, 1].astype(np.int64), gt[:, 2].astype(np.int64)] = gt[:, 3]
    return voxel


def surroundocc_scores(pred, gt_dense, class_num, region=None):
    """evaluation_semantic of one frame: [class_num, 3] of TP, GT, P; row 0 = geometry."""
    mask = gt_dense != 255
    if region is not None:
        mask &= region
    score = np.zeros((class_num, 3))
    g, p = gt_dense[mask], pred[mask]
    for j in range(class_num):
        if j == 0:
            score[j] = [((g != 0) * (p != 0)).sum(), (g != 0).sum(), (p != 0).sum()]
        else:
            score[j] = [((g == j) * (p == j)).sum(), (g == j).sum(), (p == j).sum()]
    return score


def surroundocc_figures(scores):
    """The dataset's evaluate: mean of the per-frame scores, then the ratios."""
    results = np.stack(scores, axis=0).mean(0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ious = results[:, 0] / (results[:, 1] + results[:, 2] - results[:, 0])
    return ious[1:], np.mean(ious[1:]), np.nanmean(ious[1:]) if np.any(~np.isnan(ious[1:])) else np.nan, ious[0]


def occ3d_hist(pred, gt, mask, n_cl=18):
    """Metric_mIoU.add_batch with use_image_mask: the bincount confusion matrix."""
    g, p = gt[mask], pred[mask]
    k = (g >= 0) & (g < n_cl)
    return np.bincount(n_cl * g[k].astype(int) + p[k].astype(int), minlength=n_cl ** 2).reshape(n_cl, n_cl)


def occ3d_figures(hist, free=17):
    with np.errstate(divide="ignore", invalid="ignore"):
        iou = np.diag(hist) / (hist.sum(1) + hist.sum(0) - np.diag(hist))
        occupied = np.arange(hist.shape[0]) != free
        both = hist[np.ix_(occupied, occupied)].sum()
        geo = both / (hist[occupied, :].sum() + hist[:, occupied].sum() - both)
    cls = iou[:free]
    nan = np.nanmean(cls) if np.any(~np.isnan(cls)) else np.nan
    return cls, nan, nan, geo


def confusion(gt, pred, mask, num_labels):
    """Our layout: (L + 1)^2 counts [gt][pred], index L for label 255."""
    g = np.where(gt == 255, num_labels, gt)[mask].astype(np.int64)
    p = np.where(pred == 255, num_labels, pred)[mask].astype(np.int64)
    side = num_labels + 1
    return np.bincount(g * side + p, minlength=side * side).reshape(side, side)


def centres(extents, lo, hi):
    lo, hi, n = np.asarray(lo), np.asarray(hi), np.asarray(extents)
    size = (hi - lo) / n
    axes = [lo[a] + (np.arange(n[a]) + 0.5) * size[a] for a in range(3)]
    return np.meshgrid(*axes, indexing="ij")


def partitions(extents, lo, hi, fovs, phi_min=-0.815, phi_max=np.pi / 2):
    """Boolean voxel masks [x][y][z]: 8 sectors, layer groups, FoV regions."""
    x, y, z = centres(extents, lo, hi)
    # Angles within 1e-9 of a multiple of 45 degrees (centres on a boundary up
    # to rounding) go to the interval starting there.
    eighths = (np.degrees(np.arctan2(y, x)) % 360.0) / 45
    nearest = np.round(eighths)
    sector = np.where(np.abs(eighths - nearest) < 1e-9, nearest, np.floor(eighths)).astype(int) % 8
    sectors = [sector == s for s in range(8)]
    nz = extents[2]
    groups = []
    if nz % 4 == 0:
        q = nz // 4
        k = np.broadcast_to(np.arange(nz), x.shape)
        groups = [(k >= a) & (k <= b) for a, b in [(3 * q, 4 * q - 1), (2 * q, 3 * q - 1), (q, 2 * q - 1), (0, q - 1)]]
    theta = np.arctan2(y, x)
    phi = np.arctan2(z, np.hypot(x, y))
    regions = [(np.abs(theta) <= np.radians(h) / 2) & (phi >= phi_min) & (phi <= phi_min + np.radians(v))
               for h, v in fovs]
    return sectors, groups, regions


def structured_frame(rng, extents, num_classes, free):
    """A driving-scene-like volume: ground, buildings, vegetation, poles, vehicles."""
    X, Y, Z = extents
    gt = np.full(extents, free, dtype=np.uint8)
    ground = Z // 3
    gt[:, :, ground] = rng.choice([7, 8], size=(X, Y), p=[0.7, 0.3]) % (num_classes + 1)
    for _ in range(max(1, X * Y // 800)):
        cls = rng.choice([2, 4, 5, 6, 9]) % (num_classes + 1)
        x0, y0 = rng.integers(0, X), rng.integers(0, Y)
        w, d, h = rng.integers(1, max(2, X // 8)), rng.integers(1, max(2, Y // 8)), rng.integers(1, Z - ground)
        gt[x0:x0 + w, y0:y0 + d, ground + 1:ground + 1 + h] = cls
    gt[rng.random(extents) < 0.003] = 1 % (num_classes + 1)
    pred = gt.copy()
    # Mistakes: a shifted copy in some places, random labels in others.
    shifted = np.roll(gt, rng.integers(-2, 3), axis=rng.integers(0, 2))
    moved = rng.random(extents) < 0.3
    pred[moved] = shifted[moved]
    noise = rng.random(extents) < 0.02
    pred[noise] = rng.integers(0, num_classes + 1, size=noise.sum())
    return gt, pred


BEV_OF_UNIFIED = np.array([0, 1, 1, 1, 2, 3, 4, 5, 6, 7])  # unified 0..9 -> BEV 0..7


def bev_case(rng, frames, x, y):
    """BEV maps: per-class IoU over frames of multi-label masks, and the BEV
    masks of a unified occupancy volume (a class is present in a column when
    any voxel maps to it)."""
    tp = fp = fn = np.zeros(7, dtype=np.int64)
    for f in range(frames):
        gt = rng.random((7, x, y)) < 0.2
        pred = gt ^ (rng.random((7, x, y)) < 0.1)
        gt[3] = False  # class 4 never in ground truth: IoU 0
        gt[5] = pred[5] = False  # class 6 never anywhere: IoU NaN
        if f == 0:
            gt[6] = pred[6] = False  # class 7 absent from one frame only
        valid = rng.random((x, y)) < 0.8
        emit(f"gt{f}", gt.astype(np.uint8) * rng.integers(1, 256, size=gt.shape).astype(np.uint8))
        emit(f"pred{f}", pred.astype(np.uint8))
        emit(f"valid{f}", valid.astype(np.uint8))
        tp = tp + (gt & pred & valid).sum(axis=(1, 2))
        fp = fp + (~gt & pred & valid).sum(axis=(1, 2))
        fn = fn + (gt & ~pred & valid).sum(axis=(1, 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        iou = tp / (tp + fp + fn)
    emit("iou", iou)
    emit("miou", np.array([np.nanmean(iou)]))
    volume = rng.choice(np.array([0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 255], dtype=np.uint8), size=(x, y, 6))
    mapped = np.where(volume == 255, 0, BEV_OF_UNIFIED[np.where(volume == 255, 0, volume)])
    emit("volume", volume)
    emit("volume_masks", np.stack([(mapped == b).any(axis=2) for b in range(1, 8)]).astype(np.uint8))


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--protocol", choices=["surroundocc", "occ3d", "bev"], required=True)
    parser.add_argument("--kind", choices=["random", "structured"], default="random")
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--extents", type=int, nargs=3, default=[40, 36, 16])
    parser.add_argument("--classes", type=int, default=9, help="C of the surroundocc protocol")
    parser.add_argument("--absent", type=int, nargs="*", default=[], help="classes left out of every volume")
    parser.add_argument("--fov", type=float, nargs=2, action="append", default=[], metavar=("H", "V"))
    a = parser.parse_args()
    rng = np.random.default_rng(a.seed)
    if a.protocol == "bev":
        bev_case(rng, a.frames, a.extents[0], a.extents[1])
        end()
        return
    extents = tuple(a.extents)
    occ3d = a.protocol == "occ3d"
    num_labels = 18 if occ3d else a.classes + 1
    free = 17 if occ3d else 0
    lo, hi = SURROUNDOCC_RANGE
    sectors, groups, regions = partitions(extents, lo, hi, a.fov)
    scenes = rng.integers(0, 14, size=a.frames)  # 0 = no scene

    frames = []
    for f in range(a.frames):
        if a.kind == "structured":
            gt, pred = structured_frame(rng, extents, num_labels - 1, free)
        else:
            gt = rng.integers(0, num_labels, size=extents).astype(np.uint8)
            pred = rng.integers(0, num_labels, size=extents).astype(np.uint8)
            gt[rng.random(extents) < 0.5] = free
            pred[rng.random(extents) < 0.5] = free
        for c in a.absent:
            gt[gt == c] = free
            pred[pred == c] = free
        mask = rng.random(extents) < 0.6 if occ3d else np.ones(extents, dtype=bool)
        gt[rng.random(extents) < 0.05] = 255
        if not occ3d:
            pred[rng.random(extents) < 0.01] = 255  # "occupied, no class"
        if occ3d:
            emit(f"gt{f}", gt)
            emit(f"mask{f}", mask.astype(np.uint8))
        else:
            # SurroundOcc's file form: one row per voxel that is not empty,
            # ignore written as 0; evaluated the way upstream loads it.
            ijk = np.argwhere(gt != 0)
            labels = gt[gt != 0].astype(np.int64)
            labels[labels == 255] = 0
            rows = np.concatenate([ijk, labels[:, None]], axis=1).astype(np.int64)
            emit(f"gt{f}", rows)
            gt = gt_to_voxel(load_occupancy(rows), extents)
        frames.append((gt, pred, mask))
        emit(f"pred{f}", pred)
    emit("scenes", scenes.astype(np.int32))

    def evaluate(region, frame_filter=None):
        chosen = [i for i in range(a.frames) if frame_filter is None or frame_filter(i)]
        if occ3d:
            hist = sum((occ3d_hist(frames[i][1], frames[i][0], frames[i][2] & region) for i in chosen),
                       np.zeros((18, 18), dtype=np.int64))
            return occ3d_figures(hist)
        scores = [surroundocc_scores(frames[i][1], frames[i][0], num_labels, region) for i in chosen]
        return surroundocc_figures(scores) if scores else surroundocc_figures([np.zeros((num_labels, 3))])

    def emit_figures(prefix, figures_list):
        emit(prefix + "iou", np.array([f[0] for f in figures_list]))
        emit(prefix + "miou", np.array([f[1] for f in figures_list]))
        emit(prefix + "nanmiou", np.array([f[2] for f in figures_list]))
        emit(prefix + "geo", np.array([f[3] for f in figures_list]))

    everywhere = np.ones(extents, dtype=bool)
    emit_figures("overall_", [evaluate(everywhere)])
    emit("confusion", sum((confusion(g, p, m, num_labels) for g, p, m in frames),
                          np.zeros((num_labels + 1, num_labels + 1), dtype=np.int64)))
    emit_figures("azimuth_", [evaluate(s) for s in sectors])
    if groups:
        emit_figures("vertical_", [evaluate(g) for g in groups])
    if regions:
        emit_figures("fov_", [evaluate(r) for r in regions])
    emit_figures("scene_", [evaluate(everywhere, lambda i, s=s: scenes[i] == s) for s in range(1, 14)])
    emit_figures("category_", [evaluate(everywhere, lambda i, c=c: scenes[i] > 0 and SCENE_CATEGORY[scenes[i] - 1] == c)
                               for c in range(1, 6)])
    end()


if __name__ == "__main__":
    main()
