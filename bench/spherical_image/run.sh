#!/usr/bin/env bash
# The 360° image operations on a 5760 x 2880 RGB panorama: sphereocc (Google
# Benchmark, medians of 5 repetitions, 2 and 1 threads) against numpy and
# OpenCV's cv2.remap (bench/peers/spherical_image.py, 2 threads) in one run;
# prints the table of bench/README.md.
# Usage: bench/spherical_image/run.sh [build-dir]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
cmake --build "$build" --target bench_spherical_image_remap -j 2 >/dev/null
ours=$(mktemp)
"$build/bench/spherical_image/bench_spherical_image_remap" --benchmark_repetitions=5 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$ours"
peer=$(MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 /usr/bin/python3 bench/peers/spherical_image.py)
/usr/bin/python3 - "$ours" "$peer" <<'PY'
import json, sys
ours = {b["run_name"]: b["real_time"] * 1e-3 for b in json.load(open(sys.argv[1]))["benchmarks"]
        if b.get("aggregate_name") == "median"}
peer = json.loads(sys.argv[2])
names = {"e2c": ("BM_erp_to_cube_1440", "6 x 1440^2 cube faces"),
         "e2p": ("BM_erp_to_perspective_1024", "90 deg 1024^2 view"),
         "resample": ("BM_resample_to_network", "2496 x 512 network input")}
print("| 5760x2880 RGB -> | sphereocc 2 thr ms | 1 thr ms | numpy ms | cv2 maps+remap ms | cv2 remap only ms "
      "| vs numpy | vs cv2 maps+remap | vs cv2 remap only |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for op, (bm, what) in names.items():
    t2, t1, p = ours[f"{bm}/2/real_time"], ours[f"{bm}/1/real_time"], peer[op]
    print(f"| {what} | {t2 * 1e3:.1f} | {t1 * 1e3:.1f} | {p['numpy'] * 1e3:.0f} | {p['cv2_maps'] * 1e3:.1f} | "
          f"{p['cv2_remap'] * 1e3:.1f} | {p['numpy'] / t2:.0f}x | {p['cv2_maps'] / t2:.2f}x | {p['cv2_remap'] / t2:.2f}x |")
PY
rm -f "$ours"
