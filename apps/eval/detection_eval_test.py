"""End-to-end test of sphereocc-eval --protocol detection: usage: detection_eval_test.py SPHEREOCC_EVAL.

Writes nuScenes-format results and ground truth with tools/metrics_detection.py
from fixed seeds, runs the program whole and in shards, and checks:
  - the report's figures, overall and per scene category and scene, against
    the numpy re-implementation of nuscenes-devkit's evaluation (1e-9);
  - that merging 2, 3 and 5 shard reports (in reverse order) gives the single
    run's report byte for byte;
  - that bad inputs fail with exit code 1 and a message naming the file, and
    bad usage with exit code 2.
"""
import json
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import cli_checks  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import metrics_detection as oracle  # noqa: E402

CHECKS = cli_checks.Checks(sys.argv[1])
check, run = CHECKS.check, CHECKS.run


def close(got, want):
    if want is None or np.isnan(want):
        return got is None
    return got is not None and abs(got - want) <= 1e-9


def check_entry(entry, want, classes, what):
    if want is None:
        check(entry["frames"] == 0 and entry["mean_ap"] is None and entry["nds"] is None, f"{what}: no samples")
        return
    frames, mean_ap, nds, tp_errors, ap, class_tp = want
    check(entry["frames"] == frames, f"{what}: frames {entry['frames']} vs {frames}")
    check(close(entry["mean_ap"], mean_ap), f"{what}: mAP {entry['mean_ap']} vs {mean_ap}")
    check(close(entry["nds"], nds), f"{what}: NDS {entry['nds']} vs {nds}")
    for m, w in zip(oracle.TP_METRICS, tp_errors):
        check(close(entry["tp_errors"][m], w), f"{what}: {m} {entry['tp_errors'][m]} vs {w}")
    for c, name in enumerate(classes):
        got = entry["classes"][name]
        for t, th in enumerate(oracle.THRESHOLDS):
            key = repr(th).removesuffix(".0")
            check(close(got["ap"][key], ap[c][t]), f"{what}: {name} AP@{key} {got['ap'][key]} vs {ap[c][t]}")
        for m, w in zip(oracle.TP_METRICS, class_tp[c]):
            check(close(got["tp_errors"][m], w), f"{what}: {name} {m} {got['tp_errors'][m]} vs {w}")


def test_case(root, seed, kind, set_name):
    print(f"detection case: seed {seed}, {kind}, {set_name}")
    gt, res = oracle.write_case(root, seed, kind, set_name, 50)
    out = os.path.join(root, "one.json")
    r = run("--protocol", "detection", "--gt", gt, "--pred", res, "--class-set", set_name, "--json", out)
    check("NDS" in r.stdout and "scene (major)" in r.stdout, "the text report")
    report = json.load(open(out))
    want = oracle.evaluate_files(gt, res, set_name)
    classes = list(oracle.class_set(set_name)[0])
    check_entry(report["overall"], want[0], classes, "overall")
    for k, entry in enumerate(report["scene_categories"]):
        check_entry(entry["figures"], want[1 + k], classes, f"category {entry['name']}")
    for k, entry in enumerate(report["scenes"]):
        check_entry(entry["figures"], want[6 + k], classes, f"scene {entry['name']}")
    one = open(out).read()
    for n in (2, 3, 5):
        shards = []
        for k in range(1, n + 1):
            shards.append(os.path.join(root, f"shard{k}of{n}.json"))
            run("--protocol", "detection", "--gt", gt, "--pred", res, "--class-set", set_name, "--shard", f"{k}/{n}",
                "--json", shards[-1])
        merged = os.path.join(root, f"merged{n}.json")
        run("merge", "--json", merged, *reversed(shards))
        check(open(merged).read() == one, f"{n} shards merged differ from one run")
    run("merge", "--json", os.path.join(root, "twice.json"), shards[0], shards[0], code=1, contains="is in both")


def test_hostile(root):
    gt, res = oracle.write_case(root, 9, "random", "nuscenes", 6)
    doc = json.load(open(res))
    token = next(iter(doc["results"]))

    def write(name, text):
        path = os.path.join(root, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def fails(name, text, fragment, *extra):
        path = write(name, text)
        run("--protocol", "detection", "--gt", gt, "--pred", path, *extra, code=1, contains=fragment)

    fails("nan.json", open(res).read().replace("0.", "NaN", 1), "nan.json: offset")
    fails("notjson.json", "{", "notjson.json: offset 1")
    bad = json.loads(open(res).read())
    bad["results"][token] = [{"translation": [0, 0, 0], "size": [-1, 1, 1], "rotation": [1, 0, 0, 0],
                              "detection_name": "car", "detection_score": 0.5}]
    fails("negative.json", json.dumps(bad), "extent is not positive")
    bad["results"][token][0]["size"] = [1, 1, 1]
    bad["results"][token][0]["detection_name"] = "tram"
    fails("tram.json", json.dumps(bad), "unknown detection_name 'tram'")
    bad["results"][token][0]["detection_name"] = "Vehicle"
    fails("vehicle.json", json.dumps(bad), "unknown detection_name 'Vehicle' (class set nuscenes)")
    missing = json.loads(open(res).read())
    del missing["results"][token]
    fails("missing.json", json.dumps(missing), "the samples differ")
    many = json.loads(open(res).read())
    many["results"][token] = [{"translation": [0, 0, 0], "size": [1, 1, 1], "yaw": 0, "detection_name": "car",
                               "detection_score": 0.5}] * 501
    fails("many.json", json.dumps(many), "more than 500")
    fails("empty.json", "", "empty.json: offset 0")
    run("--protocol", "detection", "--gt", os.path.join(root, "none.json"), "--pred", res, code=1,
        contains="none.json: cannot open")
    report = write("report.json", "{\"format\": \"sphereocc-detection-metrics\", \"version\": 1}")
    run("merge", "--json", os.path.join(root, "m.json"), report, code=1, contains="needs config and state")


def test_usage():
    run("--protocol", "detection", "--gt", "a", "--pred", "b", "--class-set", "kitti", code=2,
        contains="--class-set needs nuscenes or taxonomy")


def main():
    with tempfile.TemporaryDirectory() as root:
        test_usage()
        for i, (seed, kind, set_name) in enumerate([(11, "ties", "nuscenes"), (12, "random", "taxonomy")]):
            os.makedirs(os.path.join(root, str(i)))
            test_case(os.path.join(root, str(i)), seed, kind, set_name)
        os.makedirs(os.path.join(root, "h"))
        test_hostile(os.path.join(root, "h"))
    CHECKS.finish()


if __name__ == "__main__":
    main()
