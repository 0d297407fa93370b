// zlib wrappers of sphereocc::io: exact-size inflation (the zip-bomb guard of
// .npz and PNG), CRC-32, and zlib-format deflation for the PNG writer.
// Users of the headers that include this one link zlib (ZLIB::ZLIB).
#pragma once

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace sphereocc::io::detail {

// zlib counts in 32-bit uInt; longer buffers go through in pieces of this size.
inline constexpr std::size_t zlib_max_piece = std::numeric_limits<uInt>::max();

enum class deflate_format { raw, zlib };

// Inflates the concatenation of `pieces` (one stream split over several
// buffers, as PNG splits it over IDAT chunks) into exactly `out.size()`
// bytes, never writing past `out`.
// Returns: an empty string on success, else the problem: a malformed stream
// (zlib's message), a stream that would inflate to more than out.size()
// bytes, one that ends short of it, or bytes left after the end of the stream.
inline std::string inflate_exact(std::span<const std::span<const std::byte>> pieces, std::span<std::byte> out,
                                 deflate_format format) {
  z_stream z{};
  if (inflateInit2(&z, format == deflate_format::raw ? -MAX_WBITS : MAX_WBITS) != Z_OK) return "zlib cannot start";
  struct ender {
    z_stream& z;
    explicit ender(z_stream& stream) : z(stream) {}
    ender(const ender&) = delete;
    ender& operator=(const ender&) = delete;
    ~ender() { inflateEnd(&z); }
  } end_on_exit{z};
  Bytef spare;  // one byte past `out`: receiving anything there means the stream is too long
  std::string too_long = "inflates to more than " + std::to_string(out.size()) + " bytes";
  std::size_t total = 0;
  for (const auto piece : pieces) total += piece.size();
  std::size_t piece = 0, offset = 0;  // where the next input starts
  for (;;) {
    if (z.avail_in == 0 && z.total_in < total) {
      for (; offset == pieces[piece].size(); ++piece) offset = 0;
      const std::size_t n = std::min(pieces[piece].size() - offset, zlib_max_piece);
      z.next_in = const_cast<Bytef*>(reinterpret_cast<const Bytef*>(pieces[piece].data() + offset));
      z.avail_in = static_cast<uInt>(n);
      offset += n;
    }
    if (z.avail_out == 0) {
      if (z.total_out < out.size()) {
        z.next_out = reinterpret_cast<Bytef*>(out.data() + z.total_out);
        z.avail_out = static_cast<uInt>(std::min(out.size() - z.total_out, zlib_max_piece));
      } else {
        z.next_out = &spare;
        z.avail_out = 1;
      }
    }
    const int status = inflate(&z, Z_NO_FLUSH);
    if (z.total_out > out.size()) return too_long;
    if (status == Z_STREAM_END) break;
    if (status == Z_BUF_ERROR && z.avail_in == 0 && z.total_in == total) {
      return "deflate stream ends early, after " + std::to_string(z.total_out) + " of " + std::to_string(out.size()) +
             " bytes";
    }
    if (status != Z_OK && status != Z_BUF_ERROR) {
      return std::string("malformed deflate stream (zlib: ") + (z.msg ? z.msg : "error " + std::to_string(status)) +
             ")";
    }
  }
  if (z.total_out != out.size()) {
    return "inflates to " + std::to_string(z.total_out) + " bytes, not " + std::to_string(out.size());
  }
  if (z.total_in != total) return std::to_string(total - z.total_in) + " bytes follow the end of the deflate stream";
  return {};
}

// Inflates `in` into exactly `out.size()` bytes; as above.
inline std::string inflate_exact(std::span<const std::byte> in, std::span<std::byte> out, deflate_format format) {
  const std::array<std::span<const std::byte>, 1> pieces{in};
  return inflate_exact(pieces, out, format);
}

// Returns: the CRC-32 (zip, PNG) of `bytes`, continuing from `crc`.
inline std::uint32_t crc32_of(std::span<const std::byte> bytes, std::uint32_t crc = 0) {
  uLong value = crc;
  for (std::size_t done = 0; done < bytes.size();) {
    const std::size_t piece = std::min(bytes.size() - done, zlib_max_piece);
    value = crc32(value, reinterpret_cast<const Bytef*>(bytes.data() + done), static_cast<uInt>(piece));
    done += piece;
  }
  return static_cast<std::uint32_t>(value);
}

// Returns: `in` compressed as a zlib stream at `level` (0-9).
// Throws: std::runtime_error if zlib fails (it only can on exhausted memory).
inline std::vector<std::byte> deflate_zlib(std::span<const std::byte> in, int level) {
  std::vector<std::byte> out(compressBound(in.size()));
  uLongf size = out.size();
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(in.data()), in.size(),
                level) != Z_OK) {
    throw std::runtime_error("zlib compress2 failed");
  }
  out.resize(size);
  return out;
}

}  // namespace sphereocc::io::detail
