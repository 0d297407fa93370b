#!/usr/bin/env bash
# RayIoU of one Occ3D frame from 8 origins with sphereocc (bench_metrics_rayiou,
# Google Benchmark, medians of 5 repetitions, 1 and 2 threads) and with the
# numpy re-implementation of SparseOcc (bench/peers/metrics_rayiou.py, median
# of 5 runs, one thread) on the same frame in one run; prints the table of
# bench/README.md.
# Usage: bench/metrics/rayiou_run.sh [build-dir]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
cmake --build "$build" --target bench_metrics_rayiou -j 2 >/dev/null
data=$(mktemp -d)
ours=$(mktemp)
trap 'rm -rf "$data" "$ours"' EXIT
/usr/bin/python3 bench/peers/metrics_rayiou.py --write "$data"
SPHEREOCC_BENCH_DATA=$data "$build/bench/metrics/bench_metrics_rayiou" \
  --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_format=json >"$ours"
peer=$(MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 /usr/bin/python3 bench/peers/metrics_rayiou.py \
  --time "$data")
/usr/bin/python3 - "$ours" "$peer" <<'PY'
import json, sys
ours = {b["run_name"].removeprefix("BM_rayiou_frame/").removesuffix("/real_time"): b["real_time"] * 1e-3
        for b in json.load(open(sys.argv[1]))["benchmarks"] if b.get("aggregate_name") == "median"}
peer = json.loads(sys.argv[2])["rayiou_frame"]
rays = 8 * 14040
print(f"{'threads':>7} {'sphereocc ms':>13} {'numpy ms':>9} {'Mrays/s':>8} {'vs numpy':>9}")
for threads, t in ours.items():
    print(f"{threads:>7} {t * 1e3:>13.1f} {peer * 1e3:>9.0f} {rays / t / 1e6:>8.2f} {peer / t:>8.1f}x")
PY
