"""numpy oracle of the nuScenes detection protocol (metrics/detection_*.hpp).

An independent re-implementation of nuscenes-devkit's algorithm
(python-sdk/nuscenes/eval/detection/algo.py accumulate / calc_ap / calc_tp,
data_classes.py DetectionMetrics, evaluate.py, common/loaders.py
filter_eval_boxes, common/utils.py), written from the devkit's code without
importing it: the boxes of all samples in one list in results-file order,
ranked by sorting (score, index) pairs and reversing, greedy matching with
a set of taken (sample, gt index) pairs, np.cumsum / np.interp at
np.linspace(0, 1, 101), the NaN-aware cummean, the per-class undefined TP
errors, nanmean over classes, NDS.

As a script:
  --write DIR --seed S --case KIND [--class-set nuscenes|taxonomy] [--samples N]
      writes DIR/gt.json and DIR/results.json (KIND: random, ties, hostile
      corners: see make_case) and prints the figures of every partition in
      the wire format of tests/support/python_oracle.hpp: frames [P],
      mean_ap [P], nds [P], tp_errors [P, 5], ap [P, C, T], class_tp [P, C, 5]
      with P = overall, the 5 major scene categories, the 13 fine scenes.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oracle_io import emit, end  # noqa: E402

THRESHOLDS = [0.5, 1.0, 2.0, 4.0]
TP_THRESHOLD = 2.0
MIN_RECALL = 0.1
MIN_PRECISION = 0.1
MEAN_AP_WEIGHT = 5
TP_METRICS = ["trans_err", "scale_err", "orient_err", "vel_err", "attr_err"]
SCENE_CATEGORY = [1, 1, 2, 2, 3, 3, 4, 4, 4, 5, 5, 5, 5]  # of fine scenes 1..13
SCENE_NAMES = ["central functional zone", "mixed residential-commercial districts",
               "cross-regional expressway corridors", "urban-rural interface zones", "waterfront areas",
               "construction zones", "elevated bridge environments", "underground confined environments",
               "multi-level structural spaces", "rural roads", "forest tracks", "village access lanes",
               "farm field tracks"]


def class_set(name):
    """(class ranges, undefined TP metrics per class, orientation period per class, attributes)."""
    if name == "nuscenes":
        ranges = {"car": 50, "truck": 50, "bus": 50, "trailer": 50, "construction_vehicle": 50, "pedestrian": 40,
                  "motorcycle": 40, "bicycle": 40, "traffic_cone": 30, "barrier": 30}
        undefined = {"traffic_cone": {"attr_err", "vel_err", "orient_err"}, "barrier": {"attr_err", "vel_err"}}
        period = {"barrier": np.pi}
        attributes = ["pedestrian.moving", "pedestrian.sitting_lying_down", "pedestrian.standing",
                      "cycle.with_rider", "cycle.without_rider", "vehicle.moving", "vehicle.parked",
                      "vehicle.stopped"]
    else:
        ranges = {"Person": 40, "Vehicle": 50, "Bike": 40}
        undefined, period = {}, {}
        attributes = ["Pedestrian", "Passenger vehicle", "Heavy vehicle", "Construction vehicle", "Moving bicycle",
                      "Stationary bicycle", "Bicycle group", "Moving motorcycle", "Stationary motorcycle",
                      "Motorcycle group", "Other cyclist"]
    return ranges, undefined, period, attributes


# ---- boxes -------------------------------------------------------------------

def quaternion_yaw(q):
    """pyquaternion's rotation_matrix of the normalised q, then arctan2 of R @ [1, 0, 0]."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q / np.linalg.norm(q)
    r = np.array([[w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]])
    v = r @ np.array([1.0, 0.0, 0.0])
    return float(np.arctan2(v[1], v[0]))


def parse_box(token, b):
    velocity = b.get("velocity", [None, None])
    return {"sample_token": token,
            "translation": [float(v) for v in b["translation"]],
            "size": [float(v) for v in b["size"]],
            "yaw": quaternion_yaw(b["rotation"]) if "rotation" in b else float(b["yaw"]),
            "velocity": [math.nan if v is None else float(v) for v in velocity],
            "name": b["detection_name"],
            "score": float(b.get("detection_score", -1.0)),
            "attribute": b.get("attribute_name", ""),
            "num_pts": int(b.get("num_pts", -1))}


def center_distance(gt, pred):
    return np.linalg.norm(np.array(pred["translation"][:2]) - np.array(gt["translation"][:2]))


def velocity_l2(gt, pred):
    return np.linalg.norm(np.array(pred["velocity"]) - np.array(gt["velocity"]))


def angle_diff(x, y, period):
    diff = (x - y + period / 2) % period - period / 2
    if diff > np.pi:
        diff = diff - 2 * np.pi
    return diff


def yaw_diff(gt, pred, period):
    return abs(angle_diff(gt["yaw"], pred["yaw"], period))


def attr_acc(gt, pred):
    if gt["attribute"] == "":
        return np.nan
    return float(gt["attribute"] == pred["attribute"])


def scale_iou(gt, pred):
    sa, sr = np.array(gt["size"]), np.array(pred["size"])
    assert all(sa > 0) and all(sr > 0)
    inter = np.prod(np.minimum(sa, sr))
    return inter / (np.prod(sa) + np.prod(sr) - inter)


def cummean(x):
    if sum(np.isnan(x)) == len(x):
        return np.ones(len(x))
    sums = np.nancumsum(x.astype(float))
    counts = np.cumsum(~np.isnan(x))
    return np.divide(sums, counts, out=np.zeros_like(sums), where=counts != 0)


# ---- the devkit's algorithm --------------------------------------------------

NELEM = 101


def no_predictions():
    return {"recall": np.linspace(0, 1, NELEM), "precision": np.zeros(NELEM), "confidence": np.zeros(NELEM),
            **{m: np.ones(NELEM) for m in TP_METRICS}}


def accumulate(gt, pred, tokens, cls, th, period):
    """gt, pred: token -> list of boxes (filtered); tokens: the results file's order."""
    npos = sum(1 for t in tokens for b in gt[t] if b["name"] == cls)
    if npos == 0:
        return no_predictions()
    preds = [b for t in tokens for b in pred[t] if b["name"] == cls]
    confs = [b["score"] for b in preds]
    ranked = [i for (v, i) in sorted((v, i) for (i, v) in enumerate(confs))][::-1]
    tp, fp, conf = [], [], []
    match = {m: [] for m in TP_METRICS}
    match["conf"] = []
    taken = set()
    for i in ranked:
        p = preds[i]
        best, best_j = np.inf, None
        for j, g in enumerate(gt[p["sample_token"]]):
            if g["name"] == cls and (p["sample_token"], j) not in taken:
                d = center_distance(g, p)
                if d < best:
                    best, best_j = d, j
        if best < th:
            taken.add((p["sample_token"], best_j))
            tp.append(1)
            fp.append(0)
            conf.append(p["score"])
            g = gt[p["sample_token"]][best_j]
            match["trans_err"].append(center_distance(g, p))
            match["vel_err"].append(velocity_l2(g, p))
            match["scale_err"].append(1 - scale_iou(g, p))
            match["orient_err"].append(yaw_diff(g, p, period))
            match["attr_err"].append(1 - attr_acc(g, p))
            match["conf"].append(p["score"])
        else:
            tp.append(0)
            fp.append(1)
            conf.append(p["score"])
    if len(match["trans_err"]) == 0:
        return no_predictions()
    tp = np.cumsum(tp).astype(float)
    fp = np.cumsum(fp).astype(float)
    conf = np.array(conf)
    prec = tp / (fp + tp)
    rec = tp / float(npos)
    rec_interp = np.linspace(0, 1, NELEM)
    prec = np.interp(rec_interp, rec, prec, right=0)
    conf = np.interp(rec_interp, rec, conf, right=0)
    out = {"recall": rec_interp, "precision": prec, "confidence": conf}
    for m in TP_METRICS:
        tmp = cummean(np.array(match[m]))
        out[m] = np.interp(conf[::-1], match["conf"][::-1], tmp[::-1])[::-1]
    return out


def calc_ap(md):
    prec = np.copy(md["precision"])[round(100 * MIN_RECALL) + 1:]
    prec -= MIN_PRECISION
    prec[prec < 0] = 0
    return float(np.mean(prec)) / (1.0 - MIN_PRECISION)


def calc_tp(md, metric):
    first = round(100 * MIN_RECALL) + 1
    nonzero = np.nonzero(md["confidence"])[0]
    last = 0 if len(nonzero) == 0 else nonzero[-1]
    if last < first:
        return 1.0
    return float(np.mean(md[metric][first:last + 1]))


def evaluate(gt, pred, tokens, classes):
    """Returns (mean_ap, nds, tp_errors[5], ap[C][T], class_tp[C][5]) of the samples in tokens."""
    ranges, undefined, period, _ = classes
    aps, tps = {}, {}
    for cls in ranges:
        aps[cls] = {}
        for th in THRESHOLDS:
            md = accumulate(gt, pred, tokens, cls, th, period.get(cls, 2 * np.pi))
            aps[cls][th] = calc_ap(md)
            if th == TP_THRESHOLD:
                tps[cls] = {m: np.nan if m in undefined.get(cls, ()) else calc_tp(md, m) for m in TP_METRICS}
    mean_ap = float(np.mean([np.mean(list(aps[c].values())) for c in ranges]))
    errors = {}
    for m in TP_METRICS:
        values = [tps[c][m] for c in ranges]
        errors[m] = float(np.nanmean(values)) if not all(np.isnan(values)) else np.nan
    scores = {m: max(0.0, 1.0 - errors[m]) for m in TP_METRICS}
    nds = (MEAN_AP_WEIGHT * mean_ap + np.sum(list(scores.values()))) / (MEAN_AP_WEIGHT + len(scores))
    return (mean_ap, nds, [errors[m] for m in TP_METRICS], [[aps[c][t] for t in THRESHOLDS] for c in ranges],
            [[tps[c][m] for m in TP_METRICS] for c in ranges])


def load(gt_path, results_path, classes):
    """Both files, filtered as filter_eval_boxes (range from the sample's ego position, num_pts == 0)."""
    ranges = classes[0]
    with open(gt_path) as f:
        gt_doc = json.load(f)
    with open(results_path) as f:
        res_doc = json.load(f)
    samples = gt_doc.get("samples", {})
    tokens = list(res_doc["results"].keys())
    assert set(tokens) == set(gt_doc["results"].keys())
    scene = {}
    for t in tokens:
        s = samples.get(t, {}).get("scene")
        scene[t] = SCENE_NAMES.index(s) + 1 if isinstance(s, str) else s

    def filtered(doc):
        out = {}
        for t, boxes in doc["results"].items():
            ego = samples.get(t, {}).get("ego_translation", [0.0, 0.0, 0.0])
            kept = []
            for b in boxes:
                box = parse_box(t, b)
                d = np.sqrt(np.sum(np.array([box["translation"][0] - ego[0], box["translation"][1] - ego[1]]) ** 2))
                if d < ranges[box["name"]] and box["num_pts"] != 0:
                    kept.append(box)
            out[t] = kept
        return out

    return filtered(gt_doc), filtered(res_doc), tokens, scene


def partitions(tokens, scene):
    parts = [tokens]
    parts += [[t for t in tokens if scene[t] is not None and SCENE_CATEGORY[scene[t] - 1] == c] for c in range(1, 6)]
    parts += [[t for t in tokens if scene[t] == s] for s in range(1, 14)]
    return parts


def evaluate_files(gt_path, results_path, set_name):
    classes = class_set(set_name)
    gt, pred, tokens, scene = load(gt_path, results_path, classes)
    out = []
    for part in partitions(tokens, scene):
        if not part:
            out.append(None)
            continue
        out.append((len(part),) + evaluate(gt, pred, part, classes))
    return out


# ---- cases -------------------------------------------------------------------

def yaw_quaternion(yaw, rng):
    """A quaternion of the yaw, scaled (pyquaternion normalises) and sometimes negated."""
    q = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]) * rng.uniform(0.5, 2.0)
    return list(-q if rng.random() < 0.3 else q)


def make_case(rng, kind, set_name, n_samples):
    """Ground truth and results for n_samples samples.

    random: random scores; ties: scores on a grid of 0.1 (ties within and
    across samples), and some predictions exactly on the ground truth. Every
    case has: (nuScenes) a class never seen and a class with predictions but
    no ground truth, boxes beyond the class range, a sample without
    predictions, a sample without ground truth, unknown velocities (null),
    missing attributes, num_pts 0, yaw given directly, scenes on most
    samples, ego positions away from the origin.
    """
    ranges, _, _, attributes = class_set(set_name)
    names = list(ranges)
    # nuScenes: trailer never appears, bus only in predictions.
    never, pred_only = ("trailer", "bus") if set_name == "nuscenes" else (None, None)
    gt_res, pr_res, samples = {}, {}, {}
    for s in range(n_samples):
        token = f"{rng.integers(1 << 62):016x}{s:04d}"
        ego = [float(rng.uniform(-500, 500)), float(rng.uniform(-500, 500)), 0.0]
        gts, preds = [], []
        n_gt = 0 if s == 1 else int(rng.integers(0, 12))
        for _ in range(n_gt):
            name = names[int(rng.integers(len(names)))]
            if name in (never, pred_only):
                name = names[0]
            r = ranges[name] * rng.uniform(0, 1.15)  # some beyond the range
            a = rng.uniform(-np.pi, np.pi)
            centre = [ego[0] + r * np.cos(a), ego[1] + r * np.sin(a), float(rng.uniform(-1, 2))]
            size = [float(v) for v in rng.uniform(0.3, 5.0, 3)]
            yaw = float(rng.uniform(-np.pi, np.pi))
            vel = [None, None] if rng.random() < 0.15 else [float(v) for v in rng.normal(0, 3, 2)]
            attr = "" if rng.random() < 0.2 else attributes[int(rng.integers(len(attributes)))]
            box = {"sample_token": token, "translation": centre, "size": size, "velocity": vel,
                   "detection_name": name, "attribute_name": attr,
                   "num_pts": 0 if rng.random() < 0.05 else int(rng.integers(1, 300))}
            if rng.random() < 0.2:
                box["yaw"] = yaw
            else:
                box["rotation"] = yaw_quaternion(yaw, rng)
            gts.append(box)
            if s == 0 or rng.random() < 0.2:
                continue  # sample 0 has no predictions; some ground truth is missed
            for _ in range(int(rng.integers(1, 3))):  # duplicates become false positives
                exact = kind == "ties" and rng.random() < 0.3
                jitter = np.zeros(3) if exact else rng.normal(0, 0.8, 3)
                pyaw = yaw + (0 if exact else float(rng.normal(0, 0.6)))
                pbox = {"sample_token": token, "translation": [float(c + j) for c, j in zip(centre, jitter)],
                        "size": [float(v * rng.uniform(0.7, 1.3)) for v in size],
                        "velocity": [float(v) for v in rng.normal(0, 3, 2)],
                        "detection_name": name if rng.random() < 0.9 else other_name(rng, names, never),
                        "detection_score": score(rng, kind),
                        "attribute_name": attr if rng.random() < 0.7 else attributes[int(rng.integers(len(attributes)))]}
                if rng.random() < 0.1:
                    pbox["yaw"] = pyaw
                else:
                    pbox["rotation"] = yaw_quaternion(pyaw, rng)
                preds.append(pbox)
        if s != 0:
            for _ in range(int(rng.integers(0, 6))):  # false positives, some of a class without ground truth
                name = pred_only if pred_only and rng.random() < 0.3 else other_name(rng, names, never)
                r = ranges[name] * rng.uniform(0, 1.2)
                a = rng.uniform(-np.pi, np.pi)
                preds.append({"sample_token": token,
                              "translation": [ego[0] + r * np.cos(a), ego[1] + r * np.sin(a), 0.5],
                              "size": [float(v) for v in rng.uniform(0.3, 5.0, 3)],
                              "rotation": yaw_quaternion(float(rng.uniform(-np.pi, np.pi)), rng),
                              "velocity": [0.0, 0.0], "detection_name": name,
                              "detection_score": score(rng, kind), "attribute_name": ""})
            order = rng.permutation(len(preds))
            preds = [preds[i] for i in order]
        gt_res[token] = gts
        pr_res[token] = preds
        info = {"ego_translation": ego}
        if s % 7 != 3:
            sc = int(rng.integers(1, 14))
            info["scene"] = SCENE_NAMES[sc - 1] if s % 5 == 0 else sc
        samples[token] = info
    # The results file lists the samples in another order than the ground truth.
    tokens = list(pr_res)
    perm = rng.permutation(len(tokens))
    pr_res = {tokens[i]: pr_res[tokens[i]] for i in perm}
    return ({"meta": {"use_lidar": True}, "results": gt_res, "samples": samples},
            {"meta": {"use_camera": True}, "results": pr_res})


def other_name(rng, names, never):
    name = names[int(rng.integers(len(names)))]
    return names[0] if name == never else name


def score(rng, kind):
    if kind == "ties":
        return float(np.round(rng.integers(1, 10) * 0.1, 1))
    return float(rng.uniform(0.01, 1.0))


def write_case(directory, seed, kind, set_name, n_samples):
    rng = np.random.default_rng(seed)
    gt, res = make_case(rng, kind, set_name, n_samples)
    os.makedirs(directory, exist_ok=True)
    gt_path, res_path = os.path.join(directory, "gt.json"), os.path.join(directory, "results.json")
    with open(gt_path, "w") as f:
        json.dump(gt, f, allow_nan=False)
    with open(res_path, "w") as f:
        json.dump(res, f, allow_nan=False)
    return gt_path, res_path


def emit_figures(figures, n_classes):
    p = len(figures)
    nan = np.nan
    frames = np.zeros(p, dtype=np.int64)
    mean_ap, nds = np.full(p, nan), np.full(p, nan)
    tp_errors = np.full((p, 5), nan)
    ap = np.full((p, n_classes, len(THRESHOLDS)), nan)
    class_tp = np.full((p, n_classes, 5), nan)
    for i, f in enumerate(figures):
        if f is None:
            continue
        frames[i], mean_ap[i], nds[i] = f[0], f[1], f[2]
        tp_errors[i], ap[i], class_tp[i] = f[3], f[4], f[5]
    for name, a in [("frames", frames), ("mean_ap", mean_ap), ("nds", nds), ("tp_errors", tp_errors), ("ap", ap),
                    ("class_tp", class_tp)]:
        emit(name, a)
    end()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--case", default="random", choices=["random", "ties"])
    ap.add_argument("--class-set", default="nuscenes", choices=["nuscenes", "taxonomy"])
    ap.add_argument("--samples", type=int, default=40)
    args = ap.parse_args()
    gt_path, res_path = write_case(args.write, args.seed, args.case, args.class_set, args.samples)
    with np.errstate(invalid="ignore"):
        figures = evaluate_files(gt_path, res_path, args.class_set)
    emit_figures(figures, len(class_set(args.class_set)[0]))


if __name__ == "__main__":
    main()
