"""SurroundOcc's occupancy losses (OccHead.loss_single and loss_utils), our own code.

For every decoder stage s (logits coarsest first), the ground truth is
brought to the stage's grid as upstream's multiscale_supervision does
(sparse indices integer-divided by the stage's ratio, the label of a coarse
voxel being the last row that falls into it), and the stage's loss
is CE(class weights) + sem_scal_loss + geo_scal_loss, weighted by
0.5^(S-1-s). Class weights are upstream's 1 / log(count + 0.001) of the
voxel counts per class (upstream feeds nuScenes' raw counts, not shares).
Upstream's ratio is 2^(S-1-s) because its finest stage is the
ground truth's grid; here it is the ground truth's grid over the stage's per
axis, which is the same for such a network and also serves a network whose
finest stage is coarser (the CI smoke configuration: 40 x 40 x 8 on the
200 x 200 x 16 grid, ratios 5, 5, 2 at the finest stage). Label 255 is ignored, as upstream.
"""
import numpy as np
import torch
import torch.nn.functional as F

IGNORE = 255


def downsample_rows(rows, ratio, shape):
    """Returns: the dense int64 (X, Y, Z) labels of sparse rows on a grid `ratio` (per axis) times coarser.

    Rows are visited in order and a later row overwrites an earlier one in
    the same coarse voxel (the outcome of upstream's scatter on CPU, here
    made explicit). Rows outside `shape` after the division raise ValueError.
    """
    rows = np.asarray(rows, np.int64)
    coarse = rows[:, :3] // np.asarray(ratio, np.int64)
    if (coarse < 0).any() or (coarse >= np.asarray(shape)).any():
        raise ValueError(f"ground truth rows fall outside the stage grid {shape}")
    linear = np.ravel_multi_index(coarse.T, shape)
    last = len(linear) - 1 - np.unique(linear[::-1], return_index=True)[1]
    dense = np.zeros(int(np.prod(shape)), np.int64)
    dense[linear[last]] = rows[last, 3]
    return torch.from_numpy(dense.reshape(shape))


def class_weights(counts):
    """Returns: upstream's weights 1 / log(count + 0.001) for voxel counts per class.

    Counts below 3 (a class never seen) are taken as 3, so that every weight
    is finite and at most 1 / log(3). Precondition: counts finite.
    """
    counts = np.maximum(np.asarray(counts, np.float64), 3.0)
    return torch.tensor(1.0 / np.log(counts + 0.001), dtype=torch.float32)


def _bce_one(x):
    # A ratio of two float sums can exceed 1 by a rounding; BCE needs [0, 1].
    x = x.clamp(0.0, 1.0)
    return F.binary_cross_entropy(x, torch.ones_like(x))


def sem_scal_loss(logits, target):
    """MonoScene's per-class precision, recall and specificity loss (logits (1, C, X, Y, Z), target (X, Y, Z))."""
    p = F.softmax(logits, dim=1)[0]
    mask = target != IGNORE
    t = target[mask]
    loss, count = logits.new_zeros(()), 0
    for c in range(p.shape[0]):
        pc = p[c][mask]
        positive = (t == c).to(pc.dtype)
        if positive.sum() == 0:
            continue
        count += 1
        hit = (pc * positive).sum()
        term = logits.new_zeros(())
        if pc.sum() > 0:
            term = term + _bce_one(hit / pc.sum())
        term = term + _bce_one(hit / positive.sum())
        if (1 - positive).sum() > 0:
            term = term + _bce_one(((1 - pc) * (1 - positive)).sum() / (1 - positive).sum())
        loss = loss + term
    return loss / max(count, 1)


def geo_scal_loss(logits, target):
    """MonoScene's occupancy precision, recall and specificity loss (class 0 = empty).

    A term whose denominator is 0 (nothing predicted occupied, nothing or
    everything occupied) is left out instead of giving NaN.
    """
    empty = F.softmax(logits, dim=1)[0, 0]
    mask = target != IGNORE
    occupied = (target[mask] != 0).to(empty.dtype)
    p_occ = 1 - empty[mask]
    hit = (occupied * p_occ).sum()
    loss = logits.new_zeros(())
    for numerator, denominator in ((hit, p_occ.sum()), (hit, occupied.sum()),
                                   (((1 - occupied) * empty[mask]).sum(), (1 - occupied).sum())):
        if denominator > 0:
            loss = loss + _bce_one(numerator / denominator)
    return loss


def occupancy_loss(stage_logits, rows, weights, grid):
    """Returns: (total, [per-stage losses]) for logits coarsest first and sparse rows on `grid` (X, Y, Z).

    Raises ValueError when a stage's grid does not divide `grid`.
    """
    total, parts = 0.0, []
    n = len(stage_logits)
    for s, logits in enumerate(stage_logits):
        shape = tuple(logits.shape[2:])
        if any(g % o for g, o in zip(grid, shape)):
            raise ValueError(f"stage {s} grid {shape} does not divide the ground truth grid {grid}")
        target = downsample_rows(rows, tuple(g // o for g, o in zip(grid, shape)), shape)
        ce = F.cross_entropy(logits, target[None], weight=weights, ignore_index=IGNORE)
        loss = (ce + sem_scal_loss(logits, target) + geo_scal_loss(logits, target)) * 0.5 ** (n - 1 - s)
        parts.append(loss)
        total = total + loss
    return total, parts
