// The main() of a fuzz target built without libFuzzer: it runs
// LLVMFuzzerTestOneInput on every regular file named on the command line or
// found in a directory named there (sorted, not recursive), prints how many,
// and fails when there were none. ctest runs it over the seed corpus, so the
// normal and sanitizer builds replay every committed input.
// With -mutations=N (a target with LLVMFuzzerCustomMutator only) it also
// runs N mutants of each input with seeds 1..N, in chains of up to
// mutation_depth from the input, as libFuzzer stacks mutations.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string_view>
#include <system_error>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

#ifndef SPHEREOCC_LIBFUZZER
extern "C" __attribute__((weak)) std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size,
                                                                     std::size_t max_size, unsigned seed);

inline constexpr unsigned mutation_depth = 5;  // libFuzzer's default -mutate_depth

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> inputs;
  unsigned mutations = 0;
  for (int k = 1; k < argc; ++k) {
    if (const std::string_view flag = argv[k]; flag.starts_with("-mutations=")) {
      const std::string_view count = flag.substr(flag.find('=') + 1);
      const auto [end, error] = std::from_chars(count.data(), count.data() + count.size(), mutations);
      if (error != std::errc() || end != count.data() + count.size() || !LLVMFuzzerCustomMutator) {
        std::fprintf(stderr, "-mutations needs a whole number and a target with a custom mutator\n");
        return 1;
      }
      continue;
    }
    const std::filesystem::path argument(argv[k]);
    if (!std::filesystem::is_directory(argument)) {
      inputs.push_back(argument);
      continue;
    }
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(argument)) {
      if (entry.is_regular_file()) files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    inputs.insert(inputs.end(), files.begin(), files.end());
  }
  for (const auto& path : inputs) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "cannot read %s\n", path.c_str());
      return 1;
    }
    const std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    std::vector<char> mutant;
    std::size_t size = 0;
    for (unsigned seed = 1; seed <= mutations; ++seed) {
      if (seed % mutation_depth == 1) {
        mutant = bytes;
        size = bytes.size();
        mutant.resize(2 * size + 4096);
      }
      auto* data = reinterpret_cast<std::uint8_t*>(mutant.data());
      size = LLVMFuzzerCustomMutator(data, size, mutant.size(), seed);
      LLVMFuzzerTestOneInput(data, size);
    }
  }
  std::printf("replayed %zu inputs and %zu mutants\n", inputs.size(), inputs.size() * mutations);
  return inputs.empty() ? 1 : 0;
}
#endif
