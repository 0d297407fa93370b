// Reading the field's files: Occ3D labels.npz, a SurroundOcc .npy, a
// Spheriverse-size ERP PNG (read and encode). Single-threaded, as the peers.
// Inputs: the directory in $SPHEREOCC_IO_BENCH_DATA, made by
// bench/peers/io_formats.py --make (bench/io/run.sh does both).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "sphereocc/io/npy.hpp"
#include "sphereocc/io/occ3d.hpp"
#include "sphereocc/io/png.hpp"

namespace io = sphereocc::io;

namespace {

std::filesystem::path data(const char* file) {
  const char* dir = std::getenv("SPHEREOCC_IO_BENCH_DATA");
  if (!dir) throw std::runtime_error("set SPHEREOCC_IO_BENCH_DATA (bench/io/run.sh does)");
  return std::filesystem::path(dir) / file;
}

void BM_read_occ3d_labels(benchmark::State& state) {
  const auto path = data("labels.npz");
  for (auto _ : state) benchmark::DoNotOptimize(io::read_occ3d_labels(path));
  state.SetBytesProcessed(state.iterations() * 3 * 640000);
}
BENCHMARK(BM_read_occ3d_labels)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_read_npy(benchmark::State& state) {
  const auto path = data("occ.npy");
  for (auto _ : state) benchmark::DoNotOptimize(io::read_npy(path));
  state.SetBytesProcessed(state.iterations() * 100000 * 4 * 8);
}
BENCHMARK(BM_read_npy)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_read_png(benchmark::State& state) {
  const auto path = data("erp.png");
  for (auto _ : state) benchmark::DoNotOptimize(io::read_png(path));
  state.SetBytesProcessed(state.iterations() * 5188 * 1979 * 3);
}
BENCHMARK(BM_read_png)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_encode_png(benchmark::State& state) {
  const auto image = io::read_png(data("erp.png"));
  for (auto _ : state) benchmark::DoNotOptimize(io::encode_png(image));
  state.SetBytesProcessed(state.iterations() * 5188 * 1979 * 3);
}
BENCHMARK(BM_encode_png)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
