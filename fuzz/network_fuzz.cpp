// Structure-aware fuzz target of the network builder (model::network): the
// input is a weights file, the target reads its configuration from the
// "sphereocc_config" metadata and builds the network with a 16 MiB limit
// (options::max_bytes), and runs it once on a fixed image when it builds.
// Every input must either be rejected with one of the documented exceptions
// (io_error, config_error, model_error, rt::weights_error, std::length_error)
// or build and run into labels of the configuration's output grid, each a
// class below num_classes; anything else (a crash, a sanitizer report,
// another exception) is a finding.
//
// The custom mutator (LLVMFuzzerCustomMutator) keeps inputs valid
// safetensors files, so that they reach config validation, the memory
// estimate and the builder rather than the file parser (safetensors_fuzz
// covers that): it decodes the input, edits the configuration (one knob by
// its type, most often one that keeps every weight's shape; one channel
// width everywhere; a consistent grid; the image size; rarely a few bytes of
// the text), a tensor's shape, dtype or values (NaN, ±Inf, huge) or the set
// of tensors, and serialises the result. Seeds: two tiny networks
// from tools/model_fuzz_corpus.py. The replay program of a normal build also
// runs chains of mutants of every seed (-mutations=N, fuzz_replay.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <vector>

#include "fuzz_replay.hpp"
#include "sphereocc/detail/json.hpp"
#include "sphereocc/io/safetensors.hpp"
#include "sphereocc/model/sphereocc.hpp"

namespace {

namespace io = sphereocc::io;
namespace model = sphereocc::model;
namespace rt = sphereocc::rt;
using sphereocc::detail::json_object;

constexpr std::uint64_t max_network_bytes = std::uint64_t{16} << 20;
// The largest tensor a mutation makes: room for a few doublings of the seeds' largest.
constexpr std::uint64_t max_tensor_bytes = std::uint64_t{1} << 20;

// Builds the network of the input's configuration and runs it once.
void build_and_run(rt::weight_store& weights) {
  static sphereocc::thread_pool pool(1);
  model::network net(model::network::config_of(weights), weights, {.max_bytes = max_network_bytes}, pool);
  const model::config& c = net.configuration();
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(c.image_width * c.image_height * 3));
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(i * 37 % 251);
  const auto result = net.run(net.preprocess(rgb, c.image_width, c.image_height, 3));
  const auto out = c.output_size();
  if (result.labels.size() != static_cast<std::size_t>(out[0] * out[1] * out[2])) __builtin_trap();
  for (const auto label : result.labels)
    if (label >= c.num_classes) __builtin_trap();
}

// A weights file the mutator edits: tensors own their bytes.
struct owned_tensor {
  std::string name;
  sphereocc::dtype type = sphereocc::dtype::f32;
  std::vector<std::int64_t> dims;
  std::vector<std::byte> data;
};

struct weights_file {
  std::vector<owned_tensor> tensors;
  std::map<std::string, std::string> metadata;
};

std::optional<weights_file> decode(std::span<const std::byte> bytes) {
  try {
    const auto file = io::parse_safetensors(bytes, "mutant");
    weights_file out{{}, file.metadata()};
    for (const auto& t : file.tensors()) {
      const auto d = t.shape.dims();
      out.tensors.push_back({t.name, t.dtype, {d.begin(), d.end()}, {t.data.begin(), t.data.end()}});
    }
    return out;
  } catch (const io::io_error&) {
    return std::nullopt;
  }
}

// Returns: the file's bytes, or nothing when they are not a valid file (a
// name twice) or would not fit max_size.
std::optional<std::vector<std::byte>> encode(const weights_file& f, std::size_t max_size) {
  std::vector<io::tensor_view> views;
  for (const auto& t : f.tensors) views.push_back({t.name, t.type, sphereocc::shape(t.dims), t.data, {}});
  try {
    auto bytes = io::serialize_safetensors(views, f.metadata, "mutant");
    if (bytes.size() > max_size) return std::nullopt;
    return bytes;
  } catch (const io::io_error&) {
    return std::nullopt;
  }
}

// Returns: the bytes of a tensor of this dtype and shape, or nothing when
// they are not whole bytes or exceed max_tensor_bytes.
std::optional<std::uint64_t> bytes_of(sphereocc::dtype type, const std::vector<std::int64_t>& dims) {
  for (const auto d : dims)
    if (d < 0 || d > static_cast<std::int64_t>(max_tensor_bytes)) return std::nullopt;
  if (dims.size() > sphereocc::max_shape_rank) return std::nullopt;
  const auto [size, problem] = io::detail::tensor_bytes(type, std::span<const std::int64_t>(dims));
  if (!problem.empty() || size > max_tensor_bytes) return std::nullopt;
  return size;
}

// Knobs a change of which keeps every weight's shape: most such mutants build and run.
constexpr std::array<std::string_view, 12> shape_neutral_knobs{
    "content_size", "csrr_regions", "image_height", "image_width", "padding",           "phi_max",
    "phi_min",      "pixel_mean",   "pixel_order",  "pixel_std",   "point_cloud_range", "upstream_normalisation"};
// The string knobs' words, each with the other valid word of its knob.
constexpr std::array<std::pair<std::string_view, std::string_view>, 9> word_pairs{{{"resnet", "internimage"},
                                                                                   {"internimage", "resnet"},
                                                                                   {"bgr", "rgb"},
                                                                                   {"rgb", "bgr"},
                                                                                   {"rtz", "xyz"},
                                                                                   {"xyz", "rtz"},
                                                                                   {"zeros", "wrap_x"},
                                                                                   {"wrap_x", "zeros"},
                                                                                   {"", ""}}};

class mutator {
 public:
  explicit mutator(unsigned seed) : rng_(seed) {}

  // One edit (libFuzzer stacks them): about half of them keep the file one
  // that builds (shape-neutral knobs, weight values).
  void mutate(weights_file& f) {
    const std::size_t what = pick(20);
    if (what < 10) mutate_config(f);
    else if (what < 15) mutate_values(f);
    else if (what < 17) mutate_shape(f);
    else if (what < 18) mutate_dtype(f);
    else mutate_tensor_set(f);
  }

 private:
  std::size_t pick(std::size_t n) { return static_cast<std::size_t>(rng_() % n); }
  template <class T, std::size_t N>
  const T& pick_of(const std::array<T, N>& a) {
    return a[pick(N)];
  }

  std::int64_t mutate_integer(std::int64_t v) {
    constexpr std::array<std::int64_t, 12> values{
        0, 1, 2, 3, 4, 8, 16, 32, 64, 1 << 20, 1 << 30, std::numeric_limits<std::int64_t>::max()};
    std::int64_t out = 0;
    switch (pick(8)) {
      case 0: return __builtin_add_overflow(v, 1, &out) ? v : out;
      case 1: return __builtin_sub_overflow(v, 1, &out) ? v : out;
      case 2: return __builtin_mul_overflow(v, 2, &out) ? v : out;
      case 3: return v / 2;
      case 4: return v == std::numeric_limits<std::int64_t>::min() ? v : -v;
      case 5: return __builtin_mul_overflow(v, 32, &out) ? v : out;
      default: return pick_of(values);
    }
  }

  double mutate_real(double v) {
    constexpr std::array<double, 8> values{0, -0.0, 1e-300, 1e300, -1.5707963267948966, 1.5707963267948966, 0.5, -50};
    switch (pick(5)) {
      case 0: return v * 2;
      case 1: return -v;
      case 2: return v + 0.25;
      case 3: return std::nextafter(v, pick(2) ? 1e308 : -1e308);
      default: return pick_of(values);
    }
  }

  // Mutates one configuration member by its type.
  template <class T>
  void mutate_member(T& x) {
    if constexpr (model::detail::is_optional<T>::value) {
      if (x && pick(3) == 0) x.reset();
      else mutate_member(x ? *x : x.emplace());
    } else if constexpr (std::is_same_v<T, bool>) {
      x = !x;
    } else if constexpr (std::is_integral_v<T>) {
      const std::int64_t v = mutate_integer(x);
      x = static_cast<T>(std::clamp<std::int64_t>(v, std::numeric_limits<T>::min(), std::numeric_limits<T>::max()));
    } else if constexpr (std::is_floating_point_v<T>) {
      x = mutate_real(x);
    } else if constexpr (std::is_same_v<T, std::string>) {
      // Mostly the knob's other valid word, sometimes any word.
      const auto other = std::ranges::find(word_pairs, x, &std::pair<std::string_view, std::string_view>::first);
      x = other != word_pairs.end() && pick(8) ? other->second : pick_of(word_pairs).first;
    } else {
      if constexpr (requires { x.push_back(x[0]); }) {
        if (x.empty() || pick(6) == 0) return x.resize(pick(5));
        if (pick(6) == 0) return x.push_back(x.back());
      }
      if (x.empty()) return;
      auto& e = x[pick(x.size())];
      mutate_member(e);
      if (pick(3) == 0) std::fill(x.begin(), x.end(), e);  // one value throughout: consistent lists
    }
  }

  // Mutates the member called `name`, or one picked at random when it is empty.
  void mutate_knob(model::config& c, std::string_view name) {
    const std::size_t chosen = pick(std::tuple_size_v<decltype(model::config_keys)>);
    std::apply(
        [&](const auto&... k) {
          std::size_t i = 0;
          const auto visit = [&](const auto& key) {
            if (name.empty() ? i++ == chosen : key.name == name) mutate_member(c.*key.member);
          };
          (visit(k), ...);
        },
        model::config_keys);
  }

  void mutate_config(weights_file& f) {
    std::string& text = f.metadata["sphereocc_config"];
    if (pick(24) == 0) {  // raw bytes: the config reader's own hostility
      const std::size_t at = text.empty() ? 0 : pick(text.size());
      switch (pick(3)) {
        case 0: text.insert(at, 1, "{}[],:\"0e-.9"[pick(12)]); break;
        case 1: text.erase(at, 1 + pick(4)); break;
        default: text.erase(std::min(text.size(), at));
      }
      return;
    }
    model::config c = read_config(text);
    switch (pick(10)) {
      case 0: {  // one channel width for every channel list and the FPN
        const std::int64_t w = std::int64_t{1} << pick(7);
        c.embed_dims = c.ffn_dims = {w, w, w};
        c.conv_input = c.conv_output = std::vector<std::int64_t>(7, w);
        c.fpn_channels = w;
        break;
      }
      case 1: {  // a consistent grid: each level half the one before
        const model::level3 g{std::int64_t{1} << pick(4), std::int64_t{1} << pick(4), std::int64_t{1} << pick(3)};
        c.grid_levels = {{4 * g[0], 4 * g[1], 4 * g[2]}, {2 * g[0], 2 * g[1], 2 * g[2]}, g};
        c.csrr_regions = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
        break;
      }
      case 2: {  // an image of other multiples of 32, its content inside it
        c.image_width = 32 * static_cast<std::int64_t>(1 + pick(8));
        c.image_height = 32 * static_cast<std::int64_t>(1 + pick(4));
        if (pick(2)) c.content_size = {{1 + static_cast<std::int64_t>(pick(c.image_width)), c.image_height}};
        break;
      }
      case 3:
      case 4:
      case 5:
      case 6:
      case 7: mutate_knob(c, pick_of(shape_neutral_knobs)); break;
      default: mutate_knob(c, "");
    }
    text = c.to_json();
  }

  // Returns: the configuration in a text, validated or not; tiny() when the
  // text is not a configuration's JSON.
  static model::config read_config(const std::string& text) {
    model::config c;
    try {
      const auto doc = sphereocc::detail::parse_json(text);
      for (const auto& member : doc.as<json_object>("an object"))
        std::apply(
            [&](const auto&... k) {
              const auto read = [&](const auto& known) {
                if (known.name == member.first) model::detail::read_member(member.second, c.*known.member);
              };
              (read(k), ...);
            },
            model::config_keys);
      return c;
    } catch (const sphereocc::detail::json_error&) {
      return model::config::tiny();
    }
  }

  owned_tensor* pick_tensor(weights_file& f) {
    return f.tensors.empty() ? nullptr : &f.tensors[pick(f.tensors.size())];
  }

  // Sets a tensor's dtype and shape, its bytes repeating the old ones; no
  // change when the new size is not whole bytes or too large.
  static void reshape(owned_tensor& t, sphereocc::dtype type, std::vector<std::int64_t> dims) {
    const auto size = bytes_of(type, dims);
    if (!size) return;
    std::vector<std::byte> data(*size);
    for (std::size_t i = 0; i < data.size() && !t.data.empty(); ++i) data[i] = t.data[i % t.data.size()];
    t.type = type;
    t.dims = std::move(dims);
    t.data = std::move(data);
  }

  void mutate_shape(weights_file& f) {
    owned_tensor* t = pick_tensor(f);
    if (!t) return;
    auto dims = t->dims;
    switch (pick(5)) {
      case 0: dims.push_back(1); break;
      case 1:
        if (!dims.empty()) dims.pop_back();
        break;
      case 2:
        if (dims.size() > 1) std::swap(dims[pick(dims.size())], dims[pick(dims.size())]);
        break;
      default:
        if (!dims.empty()) {
          auto& d = dims[pick(dims.size())];
          d = std::max<std::int64_t>(0, mutate_integer(d));
        }
    }
    reshape(*t, t->type, std::move(dims));
  }

  void mutate_dtype(weights_file& f) {
    if (owned_tensor* t = pick_tensor(f)) reshape(*t, pick_of(io::safetensors_dtypes).first, t->dims);
  }

  void mutate_values(weights_file& f) {
    owned_tensor* t = pick_tensor(f);
    if (!t || t->type != sphereocc::dtype::f32 || t->data.size() < sizeof(float)) return;
    constexpr float inf = std::numeric_limits<float>::infinity();
    constexpr std::array<float, 9> values{
        std::numeric_limits<float>::quiet_NaN(), inf, -inf, 1e30f, -1e30f, 1e-40f, 0.0f, -0.0f, 65504.0f};
    const std::size_t n = t->data.size() / sizeof(float);
    const float value = pick_of(values);
    const std::size_t count = pick(4) == 0 ? n : 1 + pick(4);  // sometimes the whole tensor
    for (std::size_t k = 0; k < count; ++k)
      std::memcpy(t->data.data() + (count == n ? k : pick(n)) * sizeof(float), &value, sizeof(float));
  }

  void mutate_tensor_set(weights_file& f) {
    if (f.tensors.empty()) return;
    const std::size_t i = pick(f.tensors.size());
    switch (pick(4)) {
      case 0: f.tensors.erase(f.tensors.begin() + static_cast<std::ptrdiff_t>(i)); break;
      case 1: f.tensors[i].name += ".x"; break;
      case 2: {
        owned_tensor copy = f.tensors[i];
        copy.name += "_copy";
        f.tensors.push_back(std::move(copy));
        break;
      }
      default: f.metadata.erase(pick(2) ? "sphereocc_config" : "format");
    }
  }

  std::mt19937_64 rng_;
};

}  // namespace

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t max_size,
                                               unsigned seed) {
  auto file = decode({reinterpret_cast<const std::byte*>(data), size});
  if (!file) file = weights_file{{}, {{"sphereocc_config", model::config::tiny().to_json()}}};  // start over
  mutator m(seed);
  for (int attempt = 0; attempt < 4; ++attempt) {
    weights_file mutant = *file;
    m.mutate(mutant);
    if (const auto bytes = encode(mutant, max_size)) {
      std::memcpy(data, bytes->data(), bytes->size());
      return bytes->size();
    }
  }
  return size;  // no mutant fits: the input unchanged
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::byte> bytes(reinterpret_cast<const std::byte*>(data),
                               reinterpret_cast<const std::byte*>(data) + size);
  std::unique_ptr<rt::weight_store> weights;
  try {
    weights = std::make_unique<rt::weight_store>(io::parse_safetensors(std::move(bytes), "input"));
  } catch (const io::io_error&) {
    return 0;
  }
  try {
    build_and_run(*weights);
  } catch (const model::config_error&) {
  } catch (const model::model_error&) {
  } catch (const rt::weights_error&) {
  } catch (const std::length_error&) {
  } catch (const io::io_error&) {}
  return 0;
}
