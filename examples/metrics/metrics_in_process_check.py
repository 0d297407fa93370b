"""Checks examples/metrics: usage: metrics_in_process_check.py METRICS_IN_PROCESS.

Rebuilds the example's six frames in numpy and evaluates them with the numpy
oracle of the metric tests (tools/metrics_oracle.py: SurroundOcc's
evaluation_semantic, partitions from np.arctan2 of the voxel centres). The
merged report must hold the oracle's per-class IoU, mIoU (nanmean) and
GeoIoU overall, per azimuth sector, per layer group, in the reduced field of
view and per scene, within 1e-9 percent; each shard must hold its three
frames and the merge must equal the single accumulator. A bad output
directory must fail naming it.
"""
import json
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from checks import CHECKS  # noqa: E402
import metrics_oracle  # noqa: E402

check, run = CHECKS.check, CHECKS.run
EXTENTS = (200, 200, 16)


def frame(f):
    i, j, k = np.meshgrid(*(np.arange(n) for n in EXTENTS), indexing="ij")
    building, tree = ((i + 7 * f) % 40 < 4) & (k < 10), ((3 * j + f) % 50 < 2) & (k < 6)
    gt = np.where(i < 2, 255, np.where(k == 0, 7, np.where(building, 4, np.where(tree, 5, 0))))
    seen = ((i + 1 + 7 * f) % 40 < 4) & (k < 10)
    pred = np.where(k == 0, 7, np.where(seen, 4, np.where(tree & (f % 2 == 0), 5, 0)))
    pred = np.where((i * 31 + j * 17 + k * 7 + f) % 97 == 0, 2, pred)
    return gt.astype(np.uint8), pred.astype(np.uint8)


def same(figure, want):
    return (figure is None and np.isnan(want)) or (figure is not None and abs(figure - 100 * want) <= 1e-9)


def compare(entry, frames, region, what):
    ious, _, nanmiou, geo = metrics_oracle.surroundocc_figures(
        [metrics_oracle.surroundocc_scores(p, g, 10, region) for g, p in frames])
    check(entry["frames"] == len(frames), f"{what}: {entry['frames']} frames, numpy {len(frames)}")
    check(same(entry["miou"], nanmiou) and same(entry["geo_iou"], geo), f"{what}: figures differ from numpy's")
    check(all(same(a, b) for a, b in zip(entry["iou"], ious)) and len(entry["iou"]) == 9, f"{what}: class IoU")


def main():
    frames = [frame(f) for f in range(6)]
    sectors, groups, regions = metrics_oracle.partitions(EXTENTS, *metrics_oracle.SURROUNDOCC_RANGE, [(180.0, 76.7)])
    with tempfile.TemporaryDirectory() as tmp:
        r = run(tmp)
        print(r.stdout)
        with open(os.path.join(tmp, "merged.json")) as f:
            merged = json.load(f)
        compare(merged, frames, None, "overall")
        for s, entry in enumerate(merged["azimuth"]):
            compare(entry, frames, sectors[s], f"sector {entry['name']}")
        for g, entry in enumerate(merged["vertical"]):
            compare(entry, frames, groups[g], f"layers {entry['name']}")
        compare(merged["fov"][0], frames, regions[0], "reduced FoV")
        for scene in (1, 2, 3):
            compare(merged["scenes"][scene - 1], frames[scene - 1::3], None, f"scene {scene}")
        for s in (0, 1):
            with open(os.path.join(tmp, f"shard{s}.json")) as f:
                check(json.load(f)["frames"] == 3, f"shard {s} does not hold 3 frames")
        _, _, nanmiou, geo = metrics_oracle.surroundocc_figures(
            [metrics_oracle.surroundocc_scores(p, g, 10) for g, p in frames])
        check(f"merged shards: 6 frames, mIoU {100 * nanmiou:.4f} %, GeoIoU {100 * geo:.4f} %, equal to the single "
              "accumulator" in r.stdout, "merge line")
        check("refused: occupancy_accumulator: ground truth has 100 voxels" in r.stdout, "bad frame not refused")
        blocker = os.path.join(tmp, "file")
        open(blocker, "w").close()
        run(os.path.join(blocker, "dir"), code=1, contains="file/dir")
        run(code=2, contains="usage")
    CHECKS.finish()


if __name__ == "__main__":
    main()
