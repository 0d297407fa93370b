"""Peer of bench/metrics/detection_bench.cpp: nuScenes detection evaluation by
tools/metrics_detection.py, the numpy re-implementation of nuscenes-devkit's
algorithm (its accumulate / calc_ap / calc_tp loops, as the devkit runs them).

  --write DIR [--samples N] [--seed S]  writes DIR/gt.json and DIR/results.json
  --time DIR [--repeat R]               evaluates them (json.load, filtering,
                                        matching, curves, every partition) R times;
                                        prints the medians {"seconds": wall,
                                        "cpu_seconds": process time} as JSON
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import metrics_detection as oracle  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--write")
    ap.add_argument("--time")
    ap.add_argument("--samples", type=int, default=6000)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    if args.write:
        oracle.write_case(args.write, args.seed, "random", "nuscenes", args.samples)
    if args.time:
        gt, res = os.path.join(args.time, "gt.json"), os.path.join(args.time, "results.json")
        wall, cpu = [], []
        for _ in range(args.repeat):
            start, start_cpu = time.perf_counter(), time.process_time()
            with np.errstate(invalid="ignore"):
                oracle.evaluate_files(gt, res, "nuscenes")
            wall.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)
        print(json.dumps({"seconds": float(np.median(wall)), "cpu_seconds": float(np.median(cpu))}))


if __name__ == "__main__":
    main()
