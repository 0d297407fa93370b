#!/usr/bin/env bash
# The full-size SphereOcc forward of a preset (baseline: ResNet-101-DCN;
# sphereocc: InternImage-T; both 2496 × 512, 200 × 200 × 16, CSRR and SER on)
# in C++ and in the PyTorch reference, same seeded weights and synthetic
# image, 2 threads each, in one run.
# PyTorch runs at its best (no_grad, contiguous layout, which docs/reference.md
# measured fastest here) with glibc malloc kept from returning memory;
# OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE are unset for the PyTorch command only.
# With bf16: the C++ forward with bf16 products (and its accuracy against
# its float forward), then PyTorch in float32 and under its own bf16 autocast.
# Usage: bench/model/run.sh [build-dir] [preset] [f32|bf16]   (default build/release baseline f32)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
preset=${2:-baseline}
precision=${3:-f32}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --build "$build" --target bench_model_forward -j "$(nproc)" >/dev/null
/usr/bin/python3 tools/reference/sphereocc_ref/run.py --config "$preset" --seed 0 --write-weights "$work/w.safetensors" \
  --synthetic-image --write-image "$work/pano.ppm" >/dev/null
echo "== sphereocc (C++), preset $preset, $precision, 3 iterations after a warm-up run"
"$build/bench/model/bench_model_forward" --weights="$work/w.safetensors" --image="$work/pano.ppm" \
  --precision="$precision" --benchmark_filter='/2/' --benchmark_counters_tabular=true
peers=("")
[ "$precision" = bf16 ] && peers+=(--autocast-bf16)
for peer in "${peers[@]}"; do
  echo "== PyTorch reference ${peer:-float32}"
  MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
    /usr/bin/python3 tools/reference/bench_forward.py --weights "$work/w.safetensors" --threads 2 --repeat 3 $peer
done
