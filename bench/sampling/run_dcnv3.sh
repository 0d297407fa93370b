#!/usr/bin/env bash
# Runs the DCNv3 benchmarks (bench/sampling/dcnv3_bench.cpp) and their
# PyTorch peers (bench/peers/sampling_dcnv3_peer.py) on the same inputs, in
# one run, and prints the ratio table (medians of 5 repetitions on our side,
# of 11 runs on PyTorch's).
#   bench/sampling/run_dcnv3.sh [build-dir [results-dir]]
# build-dir defaults to build/sampling (configured Release); results-dir, when
# given, keeps the inputs and both JSON files.
# THREADS (default 2) sets both our pool and torch.set_num_threads. The peers
# run with glibc malloc told to keep its memory
# (MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000); the DCNv3 peers
# do not multiply through OpenBLAS except the module's Linear layers, so
# OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE are unset and
# OPENBLAS_NUM_THREADS=THREADS for them.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/sampling}
threads=${THREADS:-2}
python=${SPHEREOCC_PYTHON:-/usr/bin/python3}
if [ $# -ge 2 ]; then
  work=$2
  mkdir -p "$work"
else
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
fi

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$threads" --target bench_sampling_dcnv3 >/dev/null
"$python" bench/peers/sampling_dcnv3_peer.py write "$work"
SPHEREOCC_NUM_THREADS=$threads SPHEREOCC_BENCH_INPUTS=$work "$build/bench/sampling/bench_sampling_dcnv3" \
  --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  --benchmark_out="$work/ours.json" --benchmark_out_format=json >&2
env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE OPENBLAS_NUM_THREADS="$threads" \
  MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 \
  "$python" bench/peers/sampling_dcnv3_peer.py time "$work" --threads "$threads" >"$work/peer.json"
echo "threads: $threads (ours: SPHEREOCC_NUM_THREADS, PyTorch: torch.set_num_threads)"
"$python" bench/peers/sampling_dcnv3_peer.py table "$work/ours.json" "$work/peer.json"
