// nuScenes detection evaluation of the files bench/peers/metrics_detection.py
// writes (6000 samples by default; run by bench/metrics/detection_run.sh, the
// directory is SPHEREOCC_BENCH_DATA): reading both JSON files, matching every
// sample (add), computing the figures of every partition (evaluate), and all
// three. One thread: the accumulator is single-threaded (shards run in
// parallel instead).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <string>

#include "sphereocc/metrics/detection_json.hpp"

namespace {
using namespace sphereocc;

struct inputs {
  std::string gt_path, results_path, gt_text, results_text;
  detection_file gt, results;
};

std::int64_t boxes(const detection_file& f) {
  std::int64_t n = 0;
  for (const auto& b : f.boxes) n += static_cast<std::int64_t>(b.size());
  return n;
}

void register_all(const std::string& dir) {
  auto in = std::make_shared<inputs>();
  const detection_config cfg = nuscenes_detection_config();
  in->gt_path = dir + "/gt.json";
  in->results_path = dir + "/results.json";
  in->gt_text = read_metrics_file(in->gt_path, max_detection_file_bytes);
  in->results_text = read_metrics_file(in->results_path, max_detection_file_bytes);
  in->gt = read_detection_file(in->gt_text, in->gt_path, cfg, true);
  in->results = read_detection_file(in->results_text, in->results_path, cfg, false);
  const std::int64_t n = boxes(in->gt) + boxes(in->results);
  const std::size_t samples = in->results.tokens.size();

  benchmark::RegisterBenchmark("BM_detection/read", [=](benchmark::State& state) {
    for (auto _ : state) {
      auto g = read_detection_file(in->gt_text, in->gt_path, cfg, true);
      auto r = read_detection_file(in->results_text, in->results_path, cfg, false);
      benchmark::DoNotOptimize(r.boxes.data());
    }
    state.SetItemsProcessed(state.iterations() * n);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_detection/add", [=](benchmark::State& state) {
    for (auto _ : state) {
      detection_accumulator acc(cfg);
      add_samples(acc, in->gt, in->gt_path, in->results, in->results_path, 0, samples);
      benchmark::DoNotOptimize(acc.counts().classes.data());
    }
    state.SetItemsProcessed(state.iterations() * n);
  })->Unit(benchmark::kMillisecond);
  auto acc = std::make_shared<detection_accumulator>(cfg);
  add_samples(*acc, in->gt, in->gt_path, in->results, in->results_path, 0, samples);
  benchmark::RegisterBenchmark("BM_detection/evaluate", [=](benchmark::State& state) {
    for (auto _ : state) benchmark::DoNotOptimize(acc->evaluate().overall.nds);
    state.SetItemsProcessed(state.iterations() * n);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_detection/total", [=](benchmark::State& state) {
    for (auto _ : state) {
      const auto read = [&](const std::string& path, bool ground_truth) {
        return read_detection_file(read_metrics_file(path, max_detection_file_bytes), path, cfg, ground_truth);
      };
      const auto g = read(in->gt_path, true), r = read(in->results_path, false);
      detection_accumulator a(cfg);
      add_samples(a, g, in->gt_path, r, in->results_path, 0, r.tokens.size());
      benchmark::DoNotOptimize(a.evaluate().overall.nds);
    }
    state.SetItemsProcessed(state.iterations() * n);
  })->Unit(benchmark::kMillisecond);
}
}  // namespace

int main(int argc, char** argv) {
  const char* dir = std::getenv("SPHEREOCC_BENCH_DATA");
  if (!dir) {
    std::fprintf(stderr,
                 "set SPHEREOCC_BENCH_DATA to a directory written by bench/peers/metrics_detection.py --write "
                 "(bench/metrics/detection_run.sh does both)\n");
    return 2;
  }
  register_all(dir);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
