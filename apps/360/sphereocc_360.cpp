// sphereocc-360: 360° image operations on PNG/PPM files
// (spherical_image/, docs/spherical_images.md).
//
//   sphereocc-360 e2c|c2e|e2p|p2e|rotate|resample --in A --out B [options]
//
// Angles are in degrees. Elevation ranges are `full` (the whole sphere, the
// default of every ERP input and output but resample's output),
// `spheriverse` (docs/spec.md §1, [−46.70°, 90°]) or MIN,MAX.
// The list and dict cube layouts are six files: B with _0 … _5 (list) or
// _F _R _B _L _U _D (dict) before its extension.
// Prints one line saying what it did. Usage errors print the problem and the
// usage and exit 2; a file that cannot be read or written prints one line
// naming it and exits 1.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <sphereocc/core/thread_pool.hpp>
#include <sphereocc/io/read_image.hpp>
#include <sphereocc/spherical_image.hpp>

#include "../cli.hpp"
#include "../erp_input.hpp"

namespace {

using namespace sphereocc;

constexpr const char* usage_text =
    "usage: sphereocc-360 OPERATION --in A --out B [options]\n"
    "  e2c       ERP to cubemap: [--face N (W/4)] [--layout horizon|dice|list|dict (horizon)]\n"
    "  c2e       cubemap to ERP: [--layout horizon|dice|list|dict (horizon)] [--size W,H (4N,2N)]\n"
    "  e2p       ERP to perspective: [--size W,H (1024,1024)] [--fov H,V (90,90)] [--yaw D] [--pitch D] [--roll D]\n"
    "  p2e       perspective to ERP: as e2p for the view; [--size W,H (2048,1024)] [--mask M]\n"
    "  rotate    ERP rotation: [--yaw D] [--pitch D] [--roll D]\n"
    "  resample  ERP to another ERP camera: [--size W,H (2496,512)] [--out-range R (spheriverse)]\n"
    "common: [--mode nearest|bilinear|bicubic (bilinear)] [--range R (full): the ERP's elevation range]\n"
    "        [--threads N]; R is full, spheriverse or MIN,MAX in degrees\n";

[[noreturn]] void usage(const std::string& problem) { cli::usage_exit("sphereocc-360", usage_text, problem); }

struct options {
  std::string op, in, out, mask;
  image_interpolation mode = image_interpolation::bilinear;
  cube_layout layout = cube_layout::horizon;
  std::size_t face = 0, width = 0, height = 0, threads = default_thread_count();
  double h_fov = 90, v_fov = 90, yaw = 0, pitch = 0, roll = 0;
  erp_range range = erp_range::full_sphere(), out_range = erp_range::spheriverse();
};

double parse_real(const std::string& text, const std::string& what) {
  if (const auto v = cli::parse_finite(text)) return *v;
  usage(what + " needs a finite number, got '" + text + "'");
}

std::array<double, 2> parse_pair(const std::string& text, const std::string& what) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) usage(what + " needs two numbers A,B, got '" + text + "'");
  return {parse_real(text.substr(0, comma), what), parse_real(text.substr(comma + 1), what)};
}

std::size_t parse_size(const std::string& text, const std::string& what) {
  if (const auto v = cli::parse_unsigned(text, 1, 32768)) return static_cast<std::size_t>(*v);
  usage(what + " needs an integer in [1, 32768], got '" + text + "'");
}

erp_range parse_range(const std::string& text, const std::string& what) {
  if (const auto r = cli::parse_erp_range(text)) return *r;
  usage(what + " needs full, spheriverse or MIN,MAX degrees with -90 <= MIN < MAX <= 90, got '" + text + "'");
}

options parse_options(int argc, char** argv) {
  if (argc < 2) usage("no operation");
  options o;
  o.op = argv[1];
  if (o.op == "--help" || o.op == "-h") {
    std::fputs(usage_text, stdout);
    std::exit(0);
  }
  if (o.op != "e2c" && o.op != "c2e" && o.op != "e2p" && o.op != "p2e" && o.op != "rotate" && o.op != "resample")
    usage("unknown operation '" + o.op + "'");
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--in") o.in = value();
      else if (a == "--out") o.out = value();
      else if (a == "--mask") o.mask = value();
      else if (a == "--mode") o.mode = interpolation_from_string(value());
      else if (a == "--layout") o.layout = cube_layout_from_string(value());
      else if (a == "--face") o.face = parse_size(value(), a);
      else if (a == "--size") {
        const std::string v = value();
        const auto comma = v.find(',');
        if (comma == std::string::npos) usage(a + " needs W,H, got '" + v + "'");
        o.width = parse_size(v.substr(0, comma), a);
        o.height = parse_size(v.substr(comma + 1), a);
      } else if (a == "--fov") {
        const auto [h, v] = parse_pair(value(), a);
        o.h_fov = h, o.v_fov = v;
      } else if (a == "--yaw") o.yaw = parse_real(value(), a);
      else if (a == "--pitch") o.pitch = parse_real(value(), a);
      else if (a == "--roll") o.roll = parse_real(value(), a);
      else if (a == "--range") o.range = parse_range(value(), a);
      else if (a == "--out-range") o.out_range = parse_range(value(), a);
      else if (a == "--threads") o.threads = parse_size(value(), a);
      else usage("unknown option '" + a + "'");
    } catch (const std::invalid_argument& e) {
      usage(e.what());
    }
  }
  if (o.in.empty() || o.out.empty()) usage("--in and --out are required");
  for (double fov : {o.h_fov, o.v_fov})
    if (!(fov > 0 && fov < 180)) usage("--fov needs angles in (0, 180) degrees");
  return o;
}

// Returns: path with `suffix` before its extension.
std::filesystem::path with_suffix(const std::filesystem::path& path, const std::string& suffix) {
  return path.parent_path() / (path.stem().string() + suffix + path.extension().string());
}

void write_image(const std::filesystem::path& path, const io::image& im) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  if (ext == ".png") return io::write_png(path, im);
  if (ext == ".ppm" || ext == ".pgm") return io::write_ppm(path, im);
  throw io::io_error(path.string(), "not a .png or .ppm file");
}

// The six files of a list or dict layout.
std::array<std::filesystem::path, 6> face_files(const std::string& path, cube_layout layout) {
  std::array<std::filesystem::path, 6> files;
  for (auto f : cube_faces) {
    const auto i = static_cast<std::size_t>(f);
    files[i] =
        with_suffix(path, layout == cube_layout::list ? "_" + std::to_string(i) : std::string("_") + face_letter(f));
  }
  return files;
}

perspective_camera view_of(const options& o, std::size_t w, std::size_t h) {
  constexpr double deg = std::numbers::pi / 180;
  return {w, h, o.h_fov * deg, o.v_fov * deg, o.yaw * deg, o.pitch * deg, o.roll * deg};
}

std::string size_text(const io::image& im) {
  return std::to_string(im.width) + "x" + std::to_string(im.height) + "x" + std::to_string(im.channels);
}

int run(const options& o) {
  thread_pool pool(o.threads);
  const std::string mode = to_string(o.mode);
  if (o.op == "c2e") {
    std::array<io::image, 6> files;
    std::array<image_view<const std::uint8_t>, 6> faces;
    io::image whole;
    if (o.layout == cube_layout::list || o.layout == cube_layout::dict) {
      const auto paths = face_files(o.in, o.layout);
      for (std::size_t i = 0; i < 6; ++i) {
        files[i] = io::read_image(paths[i]);
        faces[i] = view(files[i]);
      }
    } else {
      whole = io::read_image(o.in);
      try {
        faces = cube_face_views(view(std::as_const(whole)), o.layout);
      } catch (const std::invalid_argument& e) {
        throw io::io_error(o.in, e.what());
      }
    }
    const std::size_t n = faces[0].width;
    auto out = make_image(o.width ? o.width : 4 * n, o.height ? o.height : 2 * n, faces[0].channels);
    try {
      cube_to_erp<std::uint8_t>(faces, view(out), o.mode, o.range, pool);
    } catch (const std::invalid_argument& e) {
      throw io::io_error(o.in, e.what());
    }
    write_image(o.out, out);
    std::printf("c2e: %s cubemap of %zu px faces -> %s ERP %s, %s, %s\n", to_string(o.layout).c_str(), n,
                size_text(out).c_str(), cli::range_text(o.range).c_str(), mode.c_str(), o.out.c_str());
    return 0;
  }

  const io::image in = io::read_image(o.in);
  if (o.op == "e2c") {
    const std::size_t n = o.face ? o.face : std::max<std::size_t>(1, in.width / 4);
    const bool one_image = o.layout == cube_layout::horizon || o.layout == cube_layout::dice;
    std::array<io::image, 6> separate;
    io::image whole = one_image ? make_image(o.layout == cube_layout::horizon ? 6 * n : 4 * n,
                                             o.layout == cube_layout::horizon ? n : 3 * n, in.channels)
                                : io::image{};
    std::array<image_view<std::uint8_t>, 6> faces;
    if (one_image) {
      faces = cube_face_views(view(whole), o.layout);
    } else {
      for (std::size_t i = 0; i < 6; ++i) {
        separate[i] = make_image(n, n, in.channels);
        faces[i] = view(separate[i]);
      }
    }
    erp_to_cube<std::uint8_t>(view(in), faces, o.mode, o.range, pool);
    if (one_image) {
      write_image(o.out, whole);
    } else {
      const auto paths = face_files(o.out, o.layout);
      for (std::size_t i = 0; i < 6; ++i) write_image(paths[i], separate[i]);
    }
    std::printf("e2c: ERP %s %s -> %s cubemap of %zu px faces, %s, %s\n", size_text(in).c_str(),
                cli::range_text(o.range).c_str(), to_string(o.layout).c_str(), n, mode.c_str(), o.out.c_str());
  } else if (o.op == "e2p") {
    const auto camera = view_of(o, o.width ? o.width : 1024, o.height ? o.height : 1024);
    auto out = make_image(camera.width, camera.height, in.channels);
    erp_to_perspective<std::uint8_t>(view(in), view(out), camera, o.mode, o.range, pool);
    write_image(o.out, out);
    std::printf("e2p: ERP %s -> %s view, fov %gx%g deg, yaw %g pitch %g roll %g deg, %s, %s\n", size_text(in).c_str(),
                size_text(out).c_str(), o.h_fov, o.v_fov, o.yaw, o.pitch, o.roll, mode.c_str(), o.out.c_str());
  } else if (o.op == "p2e") {
    const auto camera = view_of(o, in.width, in.height);
    auto out = make_image(o.width ? o.width : 2048, o.height ? o.height : 1024, in.channels);
    auto mask = make_image(out.width, out.height, 1);
    perspective_to_erp<std::uint8_t>(view(in), camera, view(out), mask.pixels, o.mode, o.range, pool);
    write_image(o.out, out);
    std::size_t seen = 0;
    for (auto& m : mask.pixels) seen += m, m = m ? 255 : 0;
    if (!o.mask.empty()) write_image(o.mask, mask);
    std::printf("p2e: %s view, fov %gx%g deg, yaw %g pitch %g roll %g deg -> ERP %s %s, covers %.2f%%, %s, %s\n",
                size_text(in).c_str(), o.h_fov, o.v_fov, o.yaw, o.pitch, o.roll, size_text(out).c_str(),
                cli::range_text(o.range).c_str(),
                100.0 * static_cast<double>(seen) / static_cast<double>(mask.pixels.size()), mode.c_str(),
                o.out.c_str());
  } else if (o.op == "rotate") {
    constexpr double deg = std::numbers::pi / 180;
    auto out = make_image(in.width, in.height, in.channels);
    rotate_erp<std::uint8_t>(view(in), view(out), orientation(o.yaw * deg, o.pitch * deg, o.roll * deg), o.mode,
                             o.range, pool);
    write_image(o.out, out);
    std::printf("rotate: ERP %s %s by yaw %g pitch %g roll %g deg, %s, %s\n", size_text(in).c_str(),
                cli::range_text(o.range).c_str(), o.yaw, o.pitch, o.roll, mode.c_str(), o.out.c_str());
  } else {
    auto out = make_image(o.width ? o.width : 2496, o.height ? o.height : 512, in.channels);
    resample_erp<std::uint8_t>(view(in), o.range, view(out), o.out_range, o.mode, pool);
    write_image(o.out, out);
    std::printf("resample: ERP %s %s -> ERP %s %s, %s, %s\n", size_text(in).c_str(), cli::range_text(o.range).c_str(),
                size_text(out).c_str(), cli::range_text(o.out_range).c_str(), mode.c_str(), o.out.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const options o = parse_options(argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sphereocc-360: %s\n", e.what());
    return 1;
  }
}
