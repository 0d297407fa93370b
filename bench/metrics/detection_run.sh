#!/usr/bin/env bash
# nuScenes detection evaluation of 6000 samples (bench/peers/metrics_detection.py
# writes them): sphereocc (bench_metrics_detection, Google Benchmark, medians
# of 5 repetitions) and the numpy re-implementation of nuscenes-devkit's
# algorithm (tools/metrics_detection.py, median of 3 runs) on the same files in
# one run, one thread each; prints the table of bench/README.md, wall-clock
# and CPU time (the machine is shared: CPU time is the steadier figure).
# Usage: bench/metrics/detection_run.sh [build-dir] [samples]   (default build/release, 6000)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
samples=${2:-6000}
cmake --build "$build" --target bench_metrics_detection -j 2 >/dev/null
data=$(mktemp -d)
ours=$(mktemp)
trap 'rm -rf "$data" "$ours"' EXIT
/usr/bin/python3 bench/peers/metrics_detection.py --write "$data" --samples "$samples"
SPHEREOCC_BENCH_DATA=$data SPHEREOCC_NUM_THREADS=1 "$build/bench/metrics/bench_metrics_detection" \
  --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_format=json >"$ours"
peer=$(MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 /usr/bin/python3 bench/peers/metrics_detection.py \
  --time "$data")
/usr/bin/python3 - "$ours" "$peer" "$data" "$samples" <<'PY'
import json, sys
medians = [b for b in json.load(open(sys.argv[1]))["benchmarks"] if b.get("aggregate_name") == "median"]
wall = {b["run_name"].removeprefix("BM_detection/"): b["real_time"] * 1e-3 for b in medians}
cpu = {b["run_name"].removeprefix("BM_detection/"): b["cpu_time"] * 1e-3 for b in medians}
peer = json.loads(sys.argv[2])
gt = json.load(open(sys.argv[3] + "/gt.json"))["results"]
res = json.load(open(sys.argv[3] + "/results.json"))["results"]
print(f"{sys.argv[4]} samples, {sum(map(len, gt.values()))} ground-truth and {sum(map(len, res.values()))} predicted boxes")
print(f"{'step':10} {'wall ms':>9} {'cpu ms':>9}")
for step in ("read", "add", "evaluate", "total"):
    print(f"{step:10} {wall[step] * 1e3:>9.1f} {cpu[step] * 1e3:>9.1f}")
print(f"numpy devkit re-implementation, whole evaluation: wall {peer['seconds'] * 1e3:.0f} ms"
      f" = {peer['seconds'] / wall['total']:.0f}x sphereocc's total, cpu {peer['cpu_seconds'] * 1e3:.0f} ms"
      f" = {peer['cpu_seconds'] / cpu['total']:.0f}x")
PY
