#!/usr/bin/env bash
# Projects the 230,400-point sweep with sphereocc (Google Benchmark, medians of
# 5 repetitions) and with numpy and PyTorch (bench/peers/geometry_erp.py,
# medians of 51 runs) in one run, and prints the table of bench/README.md.
# Usage: bench/geometry/run.sh [build-dir]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
cmake --build "$build" --target bench_geometry_erp -j "$(nproc)" >/dev/null
ours=$(mktemp)
"$build/bench/geometry/bench_geometry_erp" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  --benchmark_format=json >"$ours"
peer=$(MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 /usr/bin/python3 bench/peers/geometry_erp.py)
/usr/bin/python3 - "$ours" "$peer" <<'PY'
import json, sys
ours = {b["run_name"]: b["real_time"] * 1e-6 for b in json.load(open(sys.argv[1]))["benchmarks"]
        if b.get("aggregate_name") == "median"}
peer = json.loads(sys.argv[2])
numpy = peer["numpy_1"]
print(f"{'implementation':34} {'threads':>7} {'median ms':>10} {'Mpoints/s':>10} {'vs numpy':>9}")
rows = [(f"sphereocc {k.split('/')[0][len('BM_xyz_to_erp_'):]}", int(k.split('/')[1]), t) for k, t in ours.items()]
rows += [("numpy (vectorised)", 1, numpy), ("torch", 1, peer["torch_1"]), ("torch", 2, peer["torch_2"])]
for name, threads, t in rows:
    print(f"{name:34} {threads:>7} {t * 1e3:>10.3f} {230400 / t / 1e6:>10.1f} {numpy / t:>8.2f}x")
PY
rm -f "$ours"
