#!/usr/bin/env bash
# Simulator throughput (bench_sim_sim, Google Benchmark, medians of 5
# repetitions, 1 and 2 threads): the 2496 × 512 ERP render and the 230,400-ray
# sweep of each category (seed 1), and a whole urban frame. No peer: these are
# absolute figures, not ratios.
# Usage: bench/sim/run.sh [build-dir]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
cmake --build "$build" --target bench_sim_sim -j 2 >/dev/null
out=$(mktemp)
trap 'rm -f "$out"' EXIT
"$build/bench/sim/bench_sim_sim" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  --benchmark_format=json >"$out"
/usr/bin/python3 - "$out" <<'PY'
import json, sys
rows = [b for b in json.load(open(sys.argv[1]))["benchmarks"] if b.get("aggregate_name") == "median"]
print(f"{'benchmark':34} {'threads':>7} {'median ms':>10} {'M items/s':>10}")
for b in rows:
    name, threads = b["run_name"].removesuffix("/real_time").rsplit("/", 1)
    rate = b.get("items_per_second")
    print(f"{name:34} {threads:>7} {b['real_time']:>10.1f} {rate / 1e6 if rate else float('nan'):>10.2f}")
PY
