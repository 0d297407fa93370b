#!/usr/bin/env bash
# The runtime's heavy ops at SphereOcc's shapes, ours (bench_runtime_ops,
# Google Benchmark, medians of 3 repetitions) against PyTorch at its best
# (bench/peers/runtime_ops.py: no_grad, the faster of contiguous and
# channels_last, glibc malloc kept from returning memory; OPENBLAS_CORETYPE and
# OPENBLAS_L2_SIZE unset for the PyTorch command only), 1 and 2 threads, in
# one run; prints the table of bench/README.md.
# Usage: bench/runtime/run.sh [build-dir]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
cmake --build "$build" --target bench_runtime_ops -j "$(nproc)" >/dev/null
ours=$(mktemp)
peer=$(mktemp)
trap 'rm -f "$ours" "$peer"' EXIT
"$build/bench/runtime/bench_runtime_ops" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_format=json >"$ours"
MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
  /usr/bin/python3 bench/peers/runtime_ops.py >"$peer" 2>/dev/null
/usr/bin/python3 - "$ours" "$peer" <<'PY'
import json, sys
ours = {}
for b in json.load(open(sys.argv[1]))["benchmarks"]:
    if b.get("aggregate_name") != "median":
        continue
    name, threads = b["run_name"].rsplit("/", 2)[0], int(b["run_name"].split("/")[-2])
    ours[(name, threads)] = (b["real_time"] * {"ms": 1e-3, "us": 1e-6, "ns": 1e-9}[b["time_unit"]], b.get("GFLOPS", 0),
                             b.get("GBps", 0))
peer = json.load(open(sys.argv[2]))
print(f"{'op':42} {'thr':>3} {'ours ms':>9} {'GFLOP/s':>8} {'GB/s':>6} {'torch ms':>9} {'layout':>16} {'torch/ours':>10}")
for (name, threads), (t, gflops, gbps) in sorted(ours.items()):
    if name.startswith(("BM_fma_peak", "BM_bf16_peak")):
        what = "FMA" if name.startswith("BM_fma") else "bf16"
        print(f"{name:42} {threads:>3} {'':>9} {gflops / 1e9 if gflops > 1e6 else gflops:>8.1f}   ({what} peak)")
        continue
    # One peer (PyTorch float32) for both paths and both precisions.
    p = peer.get(name.replace("_direct/", "/").replace("_bf16", ""), {}).get(str(threads))
    speed = f"{p['seconds'] / t:>9.2f}x" if p else ""
    torch_ms = f"{p['seconds'] * 1e3:>9.1f}" if p else ""
    layout = p["layout"] if p else ""
    print(f"{name:42} {threads:>3} {t * 1e3:>9.1f} {gflops / 1e9 if gflops > 1e6 else gflops:>8.1f} "
          f"{gbps / 1e9 if gbps > 1e6 else gbps:>6.1f} {torch_ms:>9} {layout:>16} {speed}")
PY
