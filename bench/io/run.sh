#!/usr/bin/env bash
# Reads the same files with sphereocc (Google Benchmark, medians of 5
# repetitions) and with numpy / Pillow (bench/peers/io_formats.py, medians of
# 51 runs; 11 for the PNG read, 5 for the PNG encode) in one run, all
# single-threaded, and prints the table of bench/io/README.md.
# Usage: bench/io/run.sh [build-dir]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
cmake --build "$build" --target bench_io_formats -j "$(nproc)" >/dev/null
data=$(mktemp -d)
ours=$(mktemp)
trap 'rm -rf "$data" "$ours"' EXIT
/usr/bin/python3 bench/peers/io_formats.py --make "$data"
SPHEREOCC_IO_BENCH_DATA=$data "$build/bench/io/bench_io_formats" --benchmark_repetitions=5 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$ours"
peer=$(MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 /usr/bin/python3 bench/peers/io_formats.py --time "$data")
/usr/bin/python3 - "$ours" "$peer" <<'PY'
import json, sys
ours = {b["run_name"].split("/")[0]: b["real_time"] * 1e-3 for b in json.load(open(sys.argv[1]))["benchmarks"]
        if b.get("aggregate_name") == "median"}
peer = json.loads(sys.argv[2])
rows = [("Occ3D labels.npz (3 x 640 KB, deflated)", "BM_read_occ3d_labels", "numpy_occ3d_labels", "np.load"),
        (".npy int64 (100000, 4)", "BM_read_npy", "numpy_npy", "np.load"),
        ("PNG read 5188 x 1979 RGB", "BM_read_png", "pillow_read_png", "Pillow"),
        ("PNG encode 5188 x 1979 RGB", "BM_encode_png", "pillow_encode_png", "Pillow")]
print(f"| {'operation':42} | threads | sphereocc ms | peer | peer ms | speed-up |")
print("|---|---|---|---|---|---|")
for name, ours_key, peer_key, peer_name in rows:
    o, p = ours[ours_key], peer[peer_key]
    print(f"| {name:42} | 1 | {o * 1e3:.3f} | {peer_name} | {p * 1e3:.3f} | {p / o:.2f}x |")
PY
