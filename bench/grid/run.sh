#!/usr/bin/env bash
# Voxelises one labelled 230,400-point sweep with sphereocc (bench_grid_voxelize,
# Google Benchmark, medians of 5 repetitions, 1 and 2 threads) and with numpy
# (bench/peers/grid_voxelize.py, median of 51 runs, one thread) on the same
# points in one run, and prints the table of bench/README.md.
# Usage: bench/grid/run.sh [build-dir]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
cmake --build "$build" --target bench_grid_voxelize -j "$(nproc)" >/dev/null
data=$(mktemp -d)
ours=$(mktemp)
trap 'rm -rf "$data" "$ours"' EXIT
/usr/bin/python3 bench/peers/grid_voxelize.py --write "$data"
SPHEREOCC_BENCH_DATA=$data "$build/bench/grid/bench_grid_voxelize" --benchmark_repetitions=5 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$ours"
peer=$(MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 /usr/bin/python3 bench/peers/grid_voxelize.py \
  --time "$data")
/usr/bin/python3 - "$ours" "$peer" <<'PY'
import json, sys
ours = {int(b["run_name"].split("/")[1]): b["real_time"] * 1e-3
        for b in json.load(open(sys.argv[1]))["benchmarks"] if b.get("aggregate_name") == "median"}
numpy = json.loads(sys.argv[2])["numpy_1"]
print(f"{'implementation':28} {'threads':>7} {'median ms':>10} {'Mpoints/s':>10} {'vs numpy':>9}")
rows = [("sphereocc voxelize", t, s) for t, s in sorted(ours.items())] + [("numpy (unique + lexsort)", 1, numpy)]
for name, threads, t in rows:
    print(f"{name:28} {threads:>7} {t * 1e3:>10.3f} {230400 / t / 1e6:>10.1f} {numpy / t:>8.1f}x")
PY
