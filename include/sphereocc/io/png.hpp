// PNG images: reading and writing 8-bit grey, grey + alpha, RGB and RGBA.
//
// Supported: bit depth 8, colour types 0 (grey), 4 (grey + alpha), 2 (RGB),
// 6 (RGBA), no interlacing. Rejected with an io_error naming the file: other
// bit depths (1, 2, 4, 16), palette images (colour type 3), Adam7
// interlacing, unknown compression or filter methods, and every malformation:
// a bad signature, a chunk cut short by the end of the file, a bad CRC
// (checked on every chunk), a first chunk other than IHDR, unknown critical
// chunks, non-consecutive IDAT chunks, no IDAT, no IEND, bytes after IEND,
// a zero width or height or one over image_limits, image data that does not
// inflate to exactly the rows the header declares, and row filter types over 4.
// Ancillary chunks (gAMA, tRNS, text, ...) are CRC-checked and ignored: the
// pixels are returned as stored, with no gamma or transparency applied.
// A PLTE chunk (a suggested palette) is allowed in RGB and RGBA images and
// ignored there.
//
// Writing: one IHDR, the image data in IDAT chunks of at most 1 MiB, IEND.
// Rows are filtered with the filter (of the five) whose output has the least
// sum of absolute values as signed bytes, libpng's heuristic; zlib level 6.
// Needs zlib: link ZLIB::ZLIB.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sphereocc/io/detail/bytes.hpp"
#include "sphereocc/io/detail/zlib.hpp"
#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"
#include "sphereocc/io/image.hpp"

namespace sphereocc::io {

namespace detail {

inline constexpr std::array<unsigned char, 8> png_signature{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

// The Paeth predictor of the PNG specification (section 9.4).
inline std::uint8_t paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return static_cast<std::uint8_t>(pa <= pb && pa <= pc ? a : pb <= pc ? b : c);
}

// Returns: the prediction of PNG filter `type` (0 none, 1 sub, 2 up, 3
// average, 4 Paeth) from the bytes left (a), above (b) and above-left (c).
inline int png_predict(int type, int a, int b, int c) {
  return type == 1 ? a : type == 2 ? b : type == 3 ? (a + b) / 2 : type == 4 ? paeth(a, b, c) : 0;
}

// Writes to `out` the row that filter `type` turned into `filtered`;
// `previous` is the unfiltered row above (zeros for the first row); bpp is
// the bytes per pixel. `out` may overlap `filtered` if it starts at or before
// it (byte i is read before byte i is written). One loop per filter type,
// the first pixel apart (it has no left neighbour): the decoder's hot loop.
inline void png_unfilter_row(int type, std::span<const std::uint8_t> filtered, std::span<const std::uint8_t> previous,
                             std::size_t bpp, std::span<std::uint8_t> out) {
  const std::size_t n = out.size(), first = std::min(bpp, n);
  const auto set = [&](std::size_t i, int predicted) { out[i] = static_cast<std::uint8_t>(filtered[i] + predicted); };
  switch (type) {
    case 0:
      for (std::size_t i = 0; i < n; ++i) out[i] = filtered[i];
      return;
    case 1:
      for (std::size_t i = 0; i < first; ++i) out[i] = filtered[i];
      for (std::size_t i = bpp; i < n; ++i) set(i, out[i - bpp]);
      return;
    case 2:
      for (std::size_t i = 0; i < n; ++i) set(i, previous[i]);
      return;
    case 3:
      for (std::size_t i = 0; i < first; ++i) set(i, previous[i] / 2);
      for (std::size_t i = bpp; i < n; ++i) set(i, (out[i - bpp] + previous[i]) / 2);
      return;
    default:  // 4, Paeth; the caller has rejected types over 4
      for (std::size_t i = 0; i < first; ++i) set(i, previous[i]);
      for (std::size_t i = bpp; i < n; ++i) set(i, paeth(out[i - bpp], previous[i], previous[i - bpp]));
  }
}

// Writes to `out` filter `type` of the unfiltered `row`; `previous` and bpp as above.
inline void png_filter_row(int type, std::span<const std::uint8_t> row, std::span<const std::uint8_t> previous,
                           std::size_t bpp, std::span<std::uint8_t> out) {
  for (std::size_t i = 0; i < row.size(); ++i) {
    const int a = i >= bpp ? row[i - bpp] : 0, c = i >= bpp ? previous[i - bpp] : 0;
    out[i] = static_cast<std::uint8_t>(row[i] - png_predict(type, a, previous[i], c));
  }
}

// Returns: the number of channels of PNG colour type `colour` at bit depth 8.
// Throws: io_error naming `file` for unsupported or invalid colour types.
inline std::size_t png_channels(const std::string& file, unsigned colour) {
  switch (colour) {
    case 0: return 1;
    case 2: return 3;
    case 4: return 2;
    case 6: return 4;
    case 3: throw io_error(file, "palette images (colour type 3) are not supported");
    default: throw io_error(file, "invalid colour type " + std::to_string(colour));
  }
}

inline void append_png_chunk(std::vector<std::byte>& out, std::string_view type, std::span<const std::byte> data) {
  append_be(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  append_text(out, type);
  out.insert(out.end(), data.begin(), data.end());
  append_be(out, crc32_of(std::span(out).subspan(start)));
}

}  // namespace detail

// Parses a whole PNG file held in memory; `name` names it in errors.
// Returns: the image, 1 to 4 channels of 8 bits.
// Throws: io_error "<name>: <problem>" for everything the header comment lists.
inline image parse_png(std::span<const std::byte> bytes, const std::string& name, const image_limits& limits = {}) {
  using detail::load_be;
  const auto fail = [&](const std::string& problem) { throw io_error(name, problem); };
  if (bytes.size() < 8 ||
      !std::equal(detail::png_signature.begin(), detail::png_signature.end(), bytes.begin(),
                  [](unsigned char a, std::byte b) { return a == static_cast<unsigned char>(b); })) {
    fail("bad signature: not a PNG file");
  }
  image im;
  std::size_t channels = 0;
  std::vector<std::span<const std::byte>> compressed;  // the IDAT data, one stream
  bool seen_idat = false, idat_ended = false, seen_end = false;
  std::size_t at = 8;
  for (std::size_t index = 0; !seen_end; ++index) {
    if (at == bytes.size()) fail("no IEND chunk: the file is truncated");
    if (bytes.size() - at < 12) fail("chunk at offset " + std::to_string(at) + " is truncated");
    const std::uint32_t length = load_be<std::uint32_t>(bytes.data() + at);
    const std::string type(detail::as_chars(bytes.subspan(at + 4, 4)));
    if (!std::all_of(type.begin(), type.end(),
                     [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); })) {
      fail("invalid chunk type at offset " + std::to_string(at));
    }
    if (length > 0x7fffffffu) fail("chunk '" + type + "' declares a length over 2^31 - 1");
    if (length > bytes.size() - at - 12) {
      fail("chunk '" + type + "' at offset " + std::to_string(at) + " is truncated: " + std::to_string(length) +
           " bytes declared, " + std::to_string(bytes.size() - at - 12) + " left");
    }
    const auto data = bytes.subspan(at + 8, length);
    if (detail::crc32_of(bytes.subspan(at + 4, 4 + length)) != load_be<std::uint32_t>(bytes.data() + at + 8 + length)) {
      fail("bad CRC in chunk '" + type + "' at offset " + std::to_string(at));
    }
    at += 12 + length;

    if ((index == 0) != (type == "IHDR"))
      fail(index == 0 ? "first chunk is '" + type + "', not IHDR" : "second IHDR chunk");
    if (seen_idat && type != "IDAT") idat_ended = true;
    if (type == "IHDR") {
      if (length != 13) fail("IHDR chunk of " + std::to_string(length) + " bytes, not 13");
      const std::uint32_t width = load_be<std::uint32_t>(data.data()), height = load_be<std::uint32_t>(data.data() + 4);
      const auto depth = static_cast<unsigned>(data[8]), colour = static_cast<unsigned>(data[9]);
      channels = detail::png_channels(name, colour);
      if (depth != 8) fail("bit depth " + std::to_string(depth) + " is not supported (only 8)");
      if (data[10] != std::byte{0})
        fail("unknown compression method " + std::to_string(static_cast<unsigned>(data[10])));
      if (data[11] != std::byte{0}) fail("unknown filter method " + std::to_string(static_cast<unsigned>(data[11])));
      if (data[12] == std::byte{1}) fail("interlaced (Adam7) images are not supported");
      if (data[12] != std::byte{0}) fail("unknown interlace method " + std::to_string(static_cast<unsigned>(data[12])));
      detail::check_image_size(name, width, height, channels, limits);
      im.width = width;
      im.height = height;
      im.channels = channels;
    } else if (type == "IDAT") {
      if (idat_ended) fail("IDAT chunks are not consecutive");
      seen_idat = true;
      compressed.push_back(data);
    } else if (type == "IEND") {
      if (length != 0) fail("IEND chunk is not empty");
      seen_end = true;
    } else if (type == "PLTE") {
      if (channels < 3) fail("PLTE chunk in a grey image");
      if (seen_idat) fail("PLTE chunk after IDAT");
    } else if (type[0] >= 'A' && type[0] <= 'Z') {
      fail("unknown critical chunk '" + type + "'");
    }
  }
  if (at != bytes.size()) fail(std::to_string(bytes.size() - at) + " bytes after the IEND chunk");
  if (!seen_idat) fail("no IDAT chunk");

  const std::size_t stride = im.width * im.channels;
  std::vector<std::uint8_t> raw(im.height * (stride + 1));
  const std::string problem =
      detail::inflate_exact(compressed, std::as_writable_bytes(std::span(raw)), detail::deflate_format::zlib);
  if (!problem.empty()) fail("image data: " + problem);
  // Unfiltered in place: row y moves from y·(stride + 1) + 1 to y·stride, so
  // every byte is written at or before where it is read, after it is read,
  // and the row above stays intact until row y is done.
  const std::vector<std::uint8_t> zeros(stride);
  const std::span<std::uint8_t> buffer(raw);
  for (std::size_t y = 0; y < im.height; ++y) {
    const int filter = raw[y * (stride + 1)];
    if (filter > 4) fail("bad filter type " + std::to_string(filter) + " in row " + std::to_string(y));
    const std::span<const std::uint8_t> previous = y == 0 ? std::span(zeros) : buffer.subspan((y - 1) * stride, stride);
    detail::png_unfilter_row(filter, buffer.subspan(y * (stride + 1) + 1, stride), previous, im.channels,
                             buffer.subspan(y * stride, stride));
  }
  raw.resize(im.height * stride);
  im.pixels = std::move(raw);
  return im;
}

// Reads a PNG file (memory-mapped while it is parsed).
// Returns, Throws: as parse_png, with the path as the name; also io_error when
// the file cannot be opened or is not a regular file.
inline image read_png(const std::filesystem::path& path, const image_limits& limits = {}) {
  const mapped_file file(path);
  return parse_png(file.bytes(), path.string(), limits);
}

// Returns: the bytes of a PNG file of `im` (see the header comment).
// Throws: io_error naming `name` when `im` breaks image's invariant or a
// dimension exceeds 2^31 − 1 (PNG's limit).
inline std::vector<std::byte> encode_png(const image& im, const std::string& name = "png") {
  detail::check_image(name, im);
  if (im.width > 0x7fffffffu || im.height > 0x7fffffffu)
    throw io_error(name, "dimensions over 2^31 - 1 do not fit a PNG");
  constexpr std::array<unsigned char, 5> colour_types{0, 0, 4, 2, 6};  // by channel count
  const std::size_t stride = im.width * im.channels;
  std::vector<std::uint8_t> filtered(im.height * (stride + 1));
  std::vector<std::uint8_t> candidate(stride);
  const std::vector<std::uint8_t> zeros(stride);
  for (std::size_t y = 0; y < im.height; ++y) {
    const auto row = std::span(im.pixels).subspan(y * stride, stride);
    const std::span<const std::uint8_t> previous =
        y == 0 ? std::span(zeros) : std::span(im.pixels).subspan((y - 1) * stride, stride);
    const auto out = std::span(filtered).subspan(y * (stride + 1), stride + 1);
    std::uint64_t best_cost = UINT64_MAX;
    for (int type = 0; type <= 4; ++type) {
      detail::png_filter_row(type, row, previous, im.channels, candidate);
      std::uint64_t cost = 0;
      for (const auto b : candidate)
        cost += static_cast<std::uint64_t>(std::abs(static_cast<int>(static_cast<std::int8_t>(b))));
      if (cost < best_cost) {
        best_cost = cost;
        out[0] = static_cast<std::uint8_t>(type);
        std::copy(candidate.begin(), candidate.end(), out.begin() + 1);
      }
    }
  }
  const auto compressed = detail::deflate_zlib(std::as_bytes(std::span(filtered)), 6);

  std::vector<std::byte> png;
  png.reserve(detail::png_signature.size() + compressed.size() + 64);
  for (const auto c : detail::png_signature) png.push_back(std::byte{c});
  std::vector<std::byte> header;
  detail::append_be(header, static_cast<std::uint32_t>(im.width));
  detail::append_be(header, static_cast<std::uint32_t>(im.height));
  for (const unsigned char b : {static_cast<unsigned char>(8), colour_types[im.channels], static_cast<unsigned char>(0),
                                static_cast<unsigned char>(0), static_cast<unsigned char>(0)}) {
    header.push_back(std::byte{b});
  }
  detail::append_png_chunk(png, "IHDR", header);
  constexpr std::size_t max_idat = 1 << 20;
  for (std::size_t done = 0; done < compressed.size(); done += max_idat) {
    detail::append_png_chunk(png, "IDAT",
                             std::span(compressed).subspan(done, std::min(max_idat, compressed.size() - done)));
  }
  detail::append_png_chunk(png, "IEND", {});
  return png;
}

// Writes `im` as a PNG file (through a temporary file, renamed).
// Throws: io_error naming the file as encode_png, or when it cannot be written.
inline void write_png(const std::filesystem::path& path, const image& im) {
  const auto png = encode_png(im, path.string());
  const std::array<std::span<const std::byte>, 1> pieces{png};
  write_file(path, pieces);
}

}  // namespace sphereocc::io
