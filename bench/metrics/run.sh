#!/usr/bin/env bash
# Accumulates one 200 × 200 × 16 frame per protocol and case with sphereocc
# (bench_metrics_accumulate, Google Benchmark, medians of 5 repetitions) and
# with numpy's np.bincount confusion matrix (bench/peers/metrics_bincount.py,
# medians of 51 runs) on the same frames in one run, one thread each, and
# prints the table of bench/README.md.
# Usage: bench/metrics/run.sh [build-dir]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
cmake --build "$build" --target bench_metrics_accumulate -j "$(nproc)" >/dev/null
data=$(mktemp -d)
ours=$(mktemp)
trap 'rm -rf "$data" "$ours"' EXIT
/usr/bin/python3 bench/peers/metrics_bincount.py --write "$data"
SPHEREOCC_BENCH_DATA=$data SPHEREOCC_NUM_THREADS=1 "$build/bench/metrics/bench_metrics_accumulate" \
  --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_format=json >"$ours"
peer=$(MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 /usr/bin/python3 bench/peers/metrics_bincount.py \
  --time "$data")
/usr/bin/python3 - "$ours" "$peer" <<'PY'
import json, sys
ours = {b["run_name"].removeprefix("BM_accumulate/").replace("/", "_"): b["real_time"] * 1e-6
        for b in json.load(open(sys.argv[1]))["benchmarks"] if b.get("aggregate_name") == "median"}
peer = json.loads(sys.argv[2])
print(f"{'protocol':12} {'frame':11} {'threads':>7} {'sphereocc ms':>13} {'numpy ms':>9} {'Mvoxels/s':>10} {'vs numpy':>9}")
for key, t in ours.items():
    protocol, case = key.split("_")
    print(f"{protocol:12} {case:11} {1:>7} {t * 1e3:>13.3f} {peer[key] * 1e3:>9.3f} {640000 / t / 1e6:>10.0f}"
          f" {peer[key] / t:>8.1f}x")
PY
