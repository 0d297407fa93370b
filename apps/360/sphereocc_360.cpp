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
// usage and exit 2 (apps/cli.hpp); a file that cannot be read or written prints one line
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

cli::tool tool_360() {
  const auto with_common = [](std::vector<cli::option> own) {
    std::vector<cli::option> o{cli::text("--in", "A", "the input image (.png, .ppm)").required(),
                               cli::text("--out", "B", "the output image (.png, .ppm)").required()};
    o.insert(o.end(), own.begin(), own.end());
    o.push_back(cli::choice<image_interpolation>("--mode", "the interpolation", image_interpolation::bilinear));
    o.push_back(cli::range_option("--range", "the ERP's elevation range", "full"));
    o.push_back(cli::threads_option());
    return o;
  };
  const auto size = [](const std::string& fallback) {
    return cli::text("--size", "W,H", "the output's size in pixels, each in [1, 32768] (default " + fallback + ")");
  };
  const auto layout = cli::choice<cube_layout>("--layout", "the cubemap's layout", cube_layout::horizon);
  const std::vector<cli::option> angles{cli::number("--yaw", "D", "yaw in degrees", "0"),
                                        cli::number("--pitch", "D", "pitch in degrees", "0"),
                                        cli::number("--roll", "D", "roll in degrees", "0")};
  const auto view = [&](std::vector<cli::option> own) {
    own.push_back(cli::text("--fov", "H,V", "the view's field of view in degrees, each in (0, 180)", "90,90"));
    own.insert(own.end(), angles.begin(), angles.end());
    return with_common(own);
  };
  return {
      .name = "sphereocc-360",
      .summary = "360-degree image operations on PNG/PPM files.",
      .commands = {{.name = "e2c",
                    .summary = "ERP to cubemap.",
                    .options = with_common(
                        {cli::whole("--face", "N", "the face size (default: the ERP's width / 4)", 1, 32768), layout})},
                   {.name = "c2e", .summary = "Cubemap to ERP.", .options = with_common({layout, size("4N,2N")})},
                   {.name = "e2p", .summary = "ERP to a perspective view.", .options = view({size("1024,1024")})},
                   {.name = "p2e",
                    .summary = "A perspective view to ERP.",
                    .options = view(
                        {size("2048,1024"), cli::text("--mask", "M", "where the image of the covered pixels goes")})},
                   {.name = "rotate", .summary = "ERP rotation.", .options = with_common(angles)},
                   {.name = "resample",
                    .summary = "ERP to another ERP camera.",
                    .options =
                        with_common({size("2496,512"), cli::range_option("--out-range", "the output's elevation range",
                                                                         "spheriverse")})}},
      .command_word = "operation",
      .notes =
          "Ranges R are full (the whole sphere), spheriverse ([-46.70, 90] degrees) or MIN,MAX in "
          "degrees. The list and dict cube layouts are six files: B with _0 ... _5 (list) or _F _R _B "
          "_L _U _D (dict) before its extension."};
}

struct options {
  std::string op, in, out, mask;
  image_interpolation mode = image_interpolation::bilinear;
  cube_layout layout = cube_layout::horizon;
  std::size_t face = 0, width = 0, height = 0, threads = 1;
  double h_fov = 90, v_fov = 90, yaw = 0, pitch = 0, roll = 0;
  erp_range range = erp_range::full_sphere(), out_range = erp_range::spheriverse();
};

options parse_options(int argc, char** argv) {
  static const cli::tool tool = tool_360();
  const cli::arguments a = cli::parse(tool, argc, argv);
  options o;
  o.op = a.command_name();
  o.in = a.text("--in");
  o.out = a.text("--out");
  o.mode = a.choice<image_interpolation>("--mode");
  o.range = *cli::range_of(a);
  o.threads = cli::threads_of(a);
  if (a.takes("--layout")) o.layout = a.choice<cube_layout>("--layout");
  if (a.takes("--face") && a.has("--face")) o.face = static_cast<std::size_t>(a.whole("--face"));
  if (a.takes("--mask")) o.mask = a.text("--mask");
  if (a.takes("--out-range")) o.out_range = *cli::range_of(a, "--out-range");
  if (a.takes("--size") && a.has("--size")) {
    const auto sizes = [](const std::string& text) -> std::optional<std::array<std::size_t, 2>> {
      const auto comma = text.find(',');
      if (comma == std::string::npos) return std::nullopt;
      const auto w = cli::parse_unsigned(text.substr(0, comma), 1, 32768);
      const auto h = cli::parse_unsigned(text.substr(comma + 1), 1, 32768);
      if (!w || !h) return std::nullopt;
      return std::array<std::size_t, 2>{static_cast<std::size_t>(*w), static_cast<std::size_t>(*h)};
    };
    const auto wh = *a.convert("--size", sizes, "W,H, each a whole number in [1, 32768]");
    o.width = wh[0], o.height = wh[1];
  }
  if (a.takes("--fov")) {
    const auto fov = *a.convert("--fov", cli::parse_pair, "H,V in degrees");
    if (!(fov[0] > 0 && fov[0] < 180 && fov[1] > 0 && fov[1] < 180))
      a.fail("--fov needs angles in (0, 180) degrees, got '" + a.text("--fov") + "'");
    o.h_fov = fov[0], o.v_fov = fov[1];
  }
  if (a.takes("--yaw")) o.yaw = a.number("--yaw"), o.pitch = a.number("--pitch"), o.roll = a.number("--roll");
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
