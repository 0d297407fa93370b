"""tools/train/losses.py against loops in float64 numpy (seeded cases generated here).

downsample_rows: a per-row Python loop where a later row overwrites;
sem_scal_loss and geo_scal_loss: MonoScene's formulas written out per class
in numpy; class_weights: 1 / log(count + 0.001) with the floor at 3;
occupancy_loss: the stage weights 0.5^(3-s) and the per-axis ratios, and a
stage that does not divide the grid is an error. Exits 1 on failure.
"""
import os
import sys

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "train"))
import losses  # noqa: E402

FAILURES = []


def check(ok, what):
    if not ok:
        FAILURES.append(what)
        print("FAIL:", what)


def bce_one(x):
    return -max(np.log(min(max(x, 0.0), 1.0)), -100.0)


def sem_oracle(p, t):
    total, count = 0.0, 0
    for c in range(p.shape[0]):
        pos = (t == c).astype(np.float64)
        if pos.sum() == 0:
            continue
        count += 1
        hit = (p[c] * pos).sum()
        total += bce_one(hit / p[c].sum()) + bce_one(hit / pos.sum())
        if (1 - pos).sum() > 0:
            total += bce_one(((1 - p[c]) * (1 - pos)).sum() / (1 - pos).sum())
    return total / count


def geo_oracle(p, t):
    occ, p_occ = (t != 0).astype(np.float64), 1 - p[0]
    hit = (occ * p_occ).sum()
    out = bce_one(hit / p_occ.sum()) + bce_one(hit / occ.sum())
    if (1 - occ).sum() > 0:
        out += bce_one(((1 - occ) * p[0]).sum() / (1 - occ).sum())
    return out


def main():
    rng = np.random.default_rng(11)
    grid = (8, 8, 4)
    rows = np.stack([rng.integers(0, 8, 60), rng.integers(0, 8, 60), rng.integers(0, 4, 60), rng.integers(1, 5, 60)], 1)
    for ratio in ((1, 1, 1), (2, 2, 2), (4, 2, 4)):
        shape = tuple(g // r for g, r in zip(grid, ratio))
        want = np.zeros(shape, np.int64)
        for i, j, k, label in rows:
            want[i // ratio[0], j // ratio[1], k // ratio[2]] = label
        check(np.array_equal(losses.downsample_rows(rows, ratio, shape).numpy(), want), f"downsample {ratio}")
    try:
        losses.downsample_rows(rows, (1, 1, 1), (4, 4, 4))
        check(False, "rows outside the grid accepted")
    except ValueError:
        pass

    check(np.allclose(losses.class_weights([0, 1, 10, 1e6]).numpy(),
                      1 / np.log(np.array([3, 3, 10, 1e6]) + 0.001), rtol=1e-6), "class weights")

    for case in range(4):
        logits = torch.from_numpy(rng.normal(0, 2, (1, 5) + grid))
        target = torch.from_numpy(rng.integers(0, 5, grid) * (rng.random(grid) < 0.4))
        if case == 3:
            target[...] = 2  # nothing empty: specificity terms are left out
        p = F.softmax(logits, 1)[0].numpy()
        t = target.numpy()
        check(abs(losses.sem_scal_loss(logits, target).item() - sem_oracle(p, t)) < 1e-9, f"sem_scal case {case}")
        check(abs(losses.geo_scal_loss(logits, target).item() - geo_oracle(p, t)) < 1e-9, f"geo_scal case {case}")

    stages = [torch.from_numpy(rng.normal(0, 1, (1, 5, 2 ** s, 2 ** s, 1 + (s > 1)))) for s in range(4)]
    weights = torch.rand(5, dtype=torch.float64)
    total, parts = losses.occupancy_loss(stages, rows, weights, grid)
    for s, logits in enumerate(stages):
        shape = tuple(logits.shape[2:])
        target = losses.downsample_rows(rows, tuple(g // o for g, o in zip(grid, shape)), shape)
        p, t = F.softmax(logits, 1)[0].numpy(), target.numpy()
        logp = np.log(p)
        w = weights.numpy()[t]
        ce = -(w * np.take_along_axis(logp, t[None], 0)[0]).sum() / w.sum()
        want = (ce + sem_oracle(p, t) + geo_oracle(p, t)) * 0.5 ** (3 - s)
        check(abs(parts[s].item() - want) < 1e-9, f"stage {s}: {parts[s].item()} vs {want}")
    check(abs(total.item() - sum(q.item() for q in parts)) < 1e-12, "total is the sum of the stages")
    try:
        losses.occupancy_loss([torch.zeros(1, 5, 3, 3, 1)], rows, weights, grid)
        check(False, "a stage that does not divide the grid accepted")
    except ValueError:
        pass
    sys.exit(1 if FAILURES else 0)


if __name__ == "__main__":
    main()
