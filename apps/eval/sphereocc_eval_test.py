"""End-to-end test of sphereocc-eval: usage: sphereocc_eval_test.py SPHEREOCC_EVAL.

Writes ground truth and predictions the way the field stores them (SurroundOcc
sparse .npy rows, dense uint8/int64 volumes, Occ3D labels.npz and .npz
predictions) into temporary directories from fixed seeds, runs the program
whole and in shards, and checks:
  - the report's figures against tools/metrics_oracle.py's numpy
    re-implementations of SurroundOcc's and Occ3D's evaluation (1e-9),
    overall, per azimuth sector, layer group and scene;
  - that merging shard reports gives the single run's report byte for byte;
  - that bad inputs fail with exit code 1 and a message naming the file, and
    bad usage with exit code 2.
Prints the seed of a failing case and exits 1 on the first failure.
"""
import json
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import cli_checks  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import metrics_oracle as oracle  # noqa: E402

CHECKS = cli_checks.Checks(sys.argv[1])
check, run = CHECKS.check, CHECKS.run
EXTENTS = (200, 200, 16)


def close(got, want):
    if want is None or (isinstance(want, float) and np.isnan(want)):
        return got is None
    return got is not None and abs(got - 100 * want) <= 1e-9 * 100


def check_figures(entry, figures, what):
    iou, miou, nanmiou, geo = figures
    for c, (g, w) in enumerate(zip(entry["iou"], iou)):
        check(close(g, w), f"{what}: IoU of class index {c}: {g} vs {100 * w}")
    check(close(entry["miou"], nanmiou), f"{what}: mIoU {entry['miou']} vs {100 * nanmiou}")
    if not np.isnan(miou):  # upstream's plain mean agrees whenever it is defined
        check(close(entry["miou"], miou), f"{what}: mIoU vs upstream's mean")
    check(close(entry["geo_iou"], geo), f"{what}: GeoIoU {entry['geo_iou']} vs {100 * geo}")


def surroundocc_case(root, seed):
    rng = np.random.default_rng(seed)
    gt_dir, pred_dir = os.path.join(root, "gt"), os.path.join(root, "pred")
    frames, scene_of_frame = [], {}
    scenes_file = os.path.join(root, "scenes.txt")
    with open(scenes_file, "w") as f:
        f.write("# sequence or frame, fine scene\nseq_a 3\nseq_b forest tracks\nseq_b_0003 12\n")
    for i in range(7):
        seq = "seq_a" if i < 3 else "seq_b"
        key = f"{seq}_{i:04d}"
        gt, pred = oracle.structured_frame(rng, EXTENTS, 9, 0)
        gt[rng.random(EXTENTS) < 0.02] = 255
        os.makedirs(os.path.join(gt_dir, seq), exist_ok=True)
        ijk = np.argwhere(gt != 0)
        labels = gt[gt != 0].astype(np.int64)
        labels[labels == 255] = 0
        rows = np.ascontiguousarray(np.concatenate([ijk, labels[:, None]], axis=1), dtype=np.int64)
        np.save(os.path.join(gt_dir, seq, key + ".pcd.bin.npy"), rows)
        os.makedirs(pred_dir, exist_ok=True)
        if i % 3 == 0:
            np.save(os.path.join(pred_dir, key + ".npy"), pred)
        elif i % 3 == 1:
            np.save(os.path.join(pred_dir, key + ".npy"), pred.astype(np.int64))  # argmax output, int64
        else:
            occupied = np.argwhere(pred != 0)
            sparse = np.ascontiguousarray(np.concatenate([occupied, pred[pred != 0][:, None]], axis=1), dtype=np.int64)
            np.save(os.path.join(pred_dir, key + ".npy"), sparse)
        frames.append((oracle.gt_to_voxel(oracle.load_occupancy(rows), EXTENTS), pred))
        scene_of_frame[i] = 12 if key == "seq_b_0003" else (3 if seq == "seq_a" else 11)
    np.save(os.path.join(pred_dir, "unmatched.npy"), np.zeros(EXTENTS, dtype=np.uint8))
    return gt_dir, pred_dir, scenes_file, frames, scene_of_frame


def expected_surroundocc(frames, region=None, chosen=None):
    chosen = range(len(frames)) if chosen is None else chosen
    scores = [oracle.surroundocc_scores(frames[i][1], frames[i][0], 10, region) for i in chosen]
    return oracle.surroundocc_figures(scores)


def test_surroundocc(root):
    seed = 41
    gt_dir, pred_dir, scenes, frames, scene_of_frame = surroundocc_case(root, seed)
    one = os.path.join(root, "all.json")
    r = run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", pred_dir, "--scenes", scenes, "--json", one,
            "--threads", "2", contains="1 predictions have no ground truth")
    check("mIoU" in r.stdout and "azimuth" in r.stdout and "scene (fine)" in r.stdout, "the table is printed")
    report = json.load(open(one))
    print(f"surroundocc case, seed {seed}")
    check(report["frames"] == 7, "7 frames")
    check_figures(report, expected_surroundocc(frames), "overall")
    sectors, groups, _ = oracle.partitions(EXTENTS, *oracle.SURROUNDOCC_RANGE, [])
    for s, entry in enumerate(report["azimuth"]):
        check_figures(entry, expected_surroundocc(frames, sectors[s]), f"azimuth {entry['name']}")
    for g, entry in enumerate(report["vertical"]):
        check_figures(entry, expected_surroundocc(frames, groups[g]), f"vertical {entry['name']}")
    for entry in report["scenes"]:
        chosen = [i for i in range(7) if scene_of_frame[i] == entry["id"]]
        check(entry["frames"] == len(chosen), f"scene {entry['id']} frames")
        if chosen:
            check_figures(entry, expected_surroundocc(frames, None, chosen), f"scene {entry['id']}")

    # Shards, in any number, merge into the single run's report.
    for shards in (2, 3, 8):
        parts = []
        for k in range(1, shards + 1):
            part = os.path.join(root, f"shard{k}of{shards}.json")
            run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", pred_dir, "--scenes", scenes, "--json", part,
                "--shard", f"{k}/{shards}", "--quiet")
            parts.append(part)
        merged = os.path.join(root, f"merged{shards}.json")
        run("merge", "--json", merged, *reversed(parts))
        check(open(merged).read() == open(one).read(), f"{shards} merged shards equal one pass byte for byte")

    # Hostile and mismatched inputs.
    bad = os.path.join(root, "bad_pred")
    os.makedirs(bad)
    for key in ["seq_a_0000", "seq_a_0001"]:
        np.save(os.path.join(bad, key + ".npy"), np.zeros(EXTENTS, dtype=np.uint8))
    run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", bad, code=1, contains="no prediction for 5 of 7")
    for key in ["seq_a_0002", "seq_b_0003", "seq_b_0004", "seq_b_0005", "seq_b_0006"]:
        np.save(os.path.join(bad, key + ".npy"), np.zeros(EXTENTS, dtype=np.uint8))
    wrong = np.zeros(EXTENTS, dtype=np.uint8)
    wrong[1, 2, 3] = 11
    np.save(os.path.join(bad, "seq_b_0004.npy"), wrong)
    run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", bad, code=1,
        contains="seq_b_0004.npy / ")
    run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", bad, code=1, contains="voxel (1, 2, 3) has label 11")
    np.save(os.path.join(bad, "seq_b_0004.npy"), np.zeros((200, 200), dtype=np.uint8))
    run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", bad, code=1, contains="seq_b_0004.npy: shape [200, 200]")
    np.save(os.path.join(bad, "seq_b_0004.npy"), np.full(EXTENTS, 300, dtype=np.int64))
    run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", bad, code=1, contains="label 300, outside 0..255")
    np.save(os.path.join(bad, "seq_b_0004.npy"), np.array([[1, 2, 300, 1]], dtype=np.int64))
    run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", bad, code=1, contains="row 0: voxel index")
    with open(os.path.join(bad, "seq_b_0004.npy"), "wb") as f:
        f.write(b"\x93NUMPY\x01\x00garbage")
    run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", bad, code=1, contains="seq_b_0004.npy")
    # Every prediction entirely out of range, read by two threads: rejected
    # like one bad voxel, not a corrupted heap.
    hostile = os.path.join(root, "hostile_pred")
    os.makedirs(hostile)
    for key in ["seq_a_0000", "seq_a_0001", "seq_a_0002", "seq_b_0003", "seq_b_0004", "seq_b_0005", "seq_b_0006"]:
        np.save(os.path.join(hostile, key + ".npy"), np.full(EXTENTS, 250, np.uint8))
    run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", hostile, "--threads", "2", code=1,
        contains="prediction voxel (0, 0, 0) has label 250")
    np.save(os.path.join(bad, "seq_b_0004.npy"), np.zeros(EXTENTS, dtype=np.uint8))
    os.makedirs(os.path.join(bad, "again"))
    np.save(os.path.join(bad, "again", "seq_b_0004.npy"), np.zeros(EXTENTS, dtype=np.uint8))
    run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", bad, code=1, contains="is also the key of")
    bad_scenes = os.path.join(root, "bad_scenes.txt")
    for line, shown in (("seq_a 14", "'14'"), ("seq_a 4294967297", "'4294967297'"), ("seq_a -1", "'-1'")):
        with open(bad_scenes, "w") as f:
            f.write(line + "\n")
        run("--protocol", "surroundocc", "--gt", gt_dir, "--pred", pred_dir, "--scenes", bad_scenes, code=1,
            contains=f"bad_scenes.txt: line 1: {shown} is not a scene")
    # Merging reports of different protocols fails, naming the file.
    occ = os.path.join(root, "occ3d_empty.json")
    empty_gt, empty_pred = os.path.join(root, "e_gt"), os.path.join(root, "e_pred")
    os.makedirs(empty_gt)
    os.makedirs(empty_pred)
    # Zero frames to evaluate is an error: an empty directory, or one without
    # the protocol's files (surroundocc's .npy files given to occ3d).
    run("--protocol", "occ3d", "--gt", empty_gt, "--pred", empty_pred, "--json", occ, code=1,
        contains="e_gt: no ground-truth frames")
    run("--protocol", "occ3d", "--gt", gt_dir, "--pred", pred_dir, code=1, contains="no ground-truth frames")
    check(not os.path.exists(occ), "a failed run writes no report")
    os.makedirs(os.path.join(empty_gt, "token"))
    np.savez_compressed(os.path.join(empty_gt, "token", "labels.npz"), semantics=np.full(EXTENTS, 17, np.uint8),
                        mask_lidar=np.ones(EXTENTS, np.uint8), mask_camera=np.ones(EXTENTS, np.uint8))
    np.save(os.path.join(empty_pred, "token.npy"), np.full(EXTENTS, 17, np.uint8))
    run("--protocol", "occ3d", "--gt", empty_gt, "--pred", empty_pred, "--json", occ)
    run("merge", "--json", os.path.join(root, "x.json"), one, occ, code=1, contains="occ3d_empty.json")
    with open(os.path.join(root, "broken.json"), "w") as f:
        f.write(open(one).read()[:1000])
    run("merge", "--json", os.path.join(root, "x.json"), os.path.join(root, "broken.json"), code=1,
        contains="broken.json: offset")


def test_occ3d(root):
    seed = 43
    rng = np.random.default_rng(seed)
    gt_dir, pred_dir = os.path.join(root, "gts"), os.path.join(root, "preds")
    frames = []
    for i in range(4):
        token = f"token{i:02d}"
        gt, pred = oracle.structured_frame(rng, EXTENTS, 9, 0)
        gt[gt == 0], pred[pred == 0] = 17, 17
        gt[rng.random(EXTENTS) < 0.01] = 255
        mask_camera = rng.random(EXTENTS) < 0.6
        os.makedirs(os.path.join(gt_dir, "scene-0001", token))
        np.savez_compressed(os.path.join(gt_dir, "scene-0001", token, "labels.npz"), semantics=gt,
                            mask_lidar=np.ones(EXTENTS, dtype=np.uint8), mask_camera=mask_camera.astype(np.uint8))
        os.makedirs(pred_dir, exist_ok=True)
        if i % 2:
            np.savez(os.path.join(pred_dir, token + ".npz"), semantics=pred)
        else:
            np.save(os.path.join(pred_dir, token + ".npy"), pred)
        frames.append((gt, pred, mask_camera))
    out = os.path.join(root, "occ3d.json")
    run("--protocol", "occ3d", "--gt", gt_dir, "--pred", pred_dir, "--json", out)
    report = json.load(open(out))
    print(f"occ3d case, seed {seed}")
    check(report["frames"] == 4 and len(report["iou"]) == 17, "occ3d report shape")
    hist = sum(oracle.occ3d_hist(p, g, m) for g, p, m in frames)
    check_figures(report, oracle.occ3d_figures(hist), "occ3d overall")
    sectors, _, _ = oracle.partitions(EXTENTS, [-40.0, -40.0, -1.0], [40.0, 40.0, 5.4], [])
    for s, entry in enumerate(report["azimuth"]):
        hist = sum(oracle.occ3d_hist(p, g, m & sectors[s]) for g, p, m in frames)
        check_figures(entry, oracle.occ3d_figures(hist), f"occ3d azimuth {entry['name']}")
    np.savez(os.path.join(pred_dir, "token01.npz"), prediction=frames[1][1])
    run("--protocol", "occ3d", "--gt", gt_dir, "--pred", pred_dir, code=1, contains="token01.npz: the .npz has no")


def test_usage():
    run(code=2, contains="--protocol is required")
    run("--protocol", "kitti", "--gt", "a", "--pred", "b", code=2)
    run("--protocol", "occ3d", "--gt", "a", "--pred", "b", "--shard", "0/3", code=2, contains="--shard needs k/n with 1 <= k <= n, got '0/3'")
    run("--protocol", "occ3d", "--gt", "a", "--pred", "b", "--shard", "4/3", code=2, contains="1 <= k <= n")
    run("--protocol", "occ3d", "--gt", "a", "--pred", "b", "--shard", "1/4294967297", code=2, contains="got '1/4294967297'")
    # Numbers are parsed strictly: out of range is an error, never wrapped.
    for value in ("4294967297", "0", "254", "-1", "9x", ""):
        run("--protocol", "surroundocc", "--gt", "a", "--pred", "b", "--classes", value, code=2,
            contains="--classes needs a whole number in [1, 253]")
    for value in ("0", "1025", "18446744073709551617", "+2"):
        run("--protocol", "occ3d", "--gt", "a", "--pred", "b", "--threads", value, code=2,
            contains="--threads needs a whole number in [1, 1024]")
    run("--protocol", "occ3d", "--gt", "a", "--pred", "b", "--shard", "x", code=2)
    run("--protocol", "occ3d", "--gt", "a", "--pred", "b", "--fov", "180", code=2, contains="H,V")
    run("--protocol", "occ3d", "--gt", "a", "--pred", "b", "--bogus", code=2, contains="unknown argument --bogus")
    run("merge", "--json", "out.json", code=2, contains="at least one shard report")
    run("merge", "a.json", code=2, contains="--json is required")
    run("merge", "--json", "out.json", "--bogus", "a.json", code=2, contains="unknown argument --bogus of merge")
    run("--protocol", "occ3d", "--gt", "a", "--pred", "b", "--gt", "c", code=2, contains="--gt is given twice")
    run("--protocol", "occ3d", "--gt", "a", "--pred", "b", "--azimuth-origin", "north", code=2,
        contains="--azimuth-origin needs heading or image_left, got 'north'")
    CHECKS.help_and_version(options=("--protocol", "--gt DIR", "--pred DIR", "--shard k/n", "--fov H,V", "--threads N"))
    CHECKS.help_and_version("merge", options=("--json OUT", "SHARD.json..."))
    run("--protocol", "occ3d", "--gt", "/nonexistent", "--pred", "/tmp", code=1, contains="/nonexistent: not a directory")


def main():
    with tempfile.TemporaryDirectory() as root:
        test_usage()
        for case, test in (("s", test_surroundocc), ("o", test_occ3d)):
            os.makedirs(os.path.join(root, case))
            test(os.path.join(root, case))
    CHECKS.finish()


if __name__ == "__main__":
    main()
