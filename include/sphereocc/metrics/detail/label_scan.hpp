// The inner loops of the occupancy metrics: one frame's (gt, pred) label
// pairs counted into confusion tables.
//
// Most voxels of a frame are visible "background": ground truth and
// prediction both empty/free. They are not counted one by one. Pass 1 turns
// every other ("explicit") visible voxel into a key
//   cell · side² + row · side + column     (side = num_labels + 1)
// with row and column the label, or num_labels for label 255, and packs the
// keys densely, 64 voxels at a time; it records each block's 64-bit mask of
// visible voxels, from which the caller derives background counts, and flags
// explicit voxels whose labels are invalid: the key of such a voxel is
// meaningless and may exceed the tables, so a caller must not run pass 2 on
// the keys of a scan that found one. Pass 2 is a histogram of the keys
// over table_copies interleaved copies, so that consecutive hits of one
// counter (a road voxel in every column) do not wait for each other's store
// (two copies measured faster than one or four: four spill out of L1).
//
// Pass 1 has two forms, tested against each other: with AVX-512 (BW, VBMI2)
// when the compiler targets it, compressing the explicit voxels' bytes and
// then computing their 16-bit keys 64 at a time; and a portable one
// (eight-bytes-at-a-time integer arithmetic and a bit loop). This header
// is the one place with intrinsics: pass 1 is the measured hot loop of
// bench/metrics, and xsimd 8 has neither a batch_bool → bitmask conversion
// nor a compress. Pass 2 is written four counters at a time, which also keeps
// GCC from vectorising it into gather/scatter (3–8× slower here).
#pragma once

#include <bit>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__AVX512BW__) && defined(__AVX512VBMI2__)
#include <immintrin.h>
#define SPHEREOCC_LABEL_SCAN_AVX512 1
#else
#define SPHEREOCC_LABEL_SCAN_AVX512 0
#endif

namespace sphereocc::detail {

inline constexpr std::size_t table_copies = 2;
inline constexpr std::uint8_t mixed_block = 0xff;
// Pass 1 may write this many keys past the packed ones.
inline constexpr std::size_t pack_slack = 64;

struct label_scan {
  const std::uint8_t* gt = nullptr;
  const std::uint8_t* pred = nullptr;
  const std::uint8_t* mask_a = nullptr;  // nonzero = visible; nullptr = all visible
  const std::uint8_t* mask_b = nullptr;  // a second mask, and-ed with the first
  const std::uint8_t* cell = nullptr;    // table of each voxel; nullptr = table 0
  // Optional, read instead of cell by the AVX-512 form (it saves streaming
  // the cell bytes): per block of 64, the table its voxels share up to a
  // per-lane offset, or mixed_block; lane_cell[l] is the offset of lane l.
  const std::uint8_t* block_cell = nullptr;
  const std::uint8_t* lane_cell = nullptr;  // [64]
  std::size_t size = 0;                     // voxels
  // Optional output: lane_visible[l] += the visible voxels v with v mod 64 = l.
  std::uint64_t* lane_visible = nullptr;  // [64]
  std::uint8_t background = 0;
  std::uint8_t num_labels = 1;  // valid labels 0..num_labels − 1, and 255
};

// What pass 1 found.
struct packed_keys {
  std::size_t count = 0;       // keys packed
  std::uint64_t visible = 0;   // visible voxels
  bool invalid_label = false;  // an explicit voxel has an invalid label
};

// Returns: bit b set where byte b of the 8 bytes is nonzero.
inline std::uint64_t nonzero_bytes(std::uint64_t x) {
  constexpr std::uint64_t low7 = 0x7f7f7f7f7f7f7f7fULL;
  // The high bit of each byte: set by the add when the low 7 bits are
  // nonzero, or by x itself.
  const std::uint64_t high = (((x & low7) + low7) | x) & ~low7;
  // Gathers the eight high bits into the top byte, bit b from byte b.
  return (high >> 7) * 0x0102040810204080ULL >> 56;
}

inline std::uint64_t load8(const std::uint8_t* p) {
  std::uint64_t x;
  std::memcpy(&x, p, 8);
  // Bit b of the result must be byte b in memory: little-endian order.
  if constexpr (std::endian::native == std::endian::big) x = __builtin_bswap64(x);
  return x;
}

inline bool is_visible(const label_scan& s, std::size_t v) {
  return (!s.mask_a || s.mask_a[v]) && (!s.mask_b || s.mask_b[v]);
}

// Returns: the key of voxel v; sets bad when a label is invalid.
template <std::unsigned_integral Key>
Key voxel_key(const label_scan& s, std::size_t v, bool& bad) {
  auto index = [&](std::uint8_t l) {
    bad = bad || (l >= s.num_labels && l != 255);
    return l == 255 ? s.num_labels : l;
  };
  const std::size_t side = s.num_labels + 1u;
  const std::size_t cell = s.cell ? s.cell[v] : 0;
  return static_cast<Key>((cell * side + index(s.gt[v])) * side + index(s.pred[v]));
}

// Pass 1, portable; the reference of the AVX-512 form. keys holds at least
// size + pack_slack entries, visible size / 64.
template <std::unsigned_integral Key>
packed_keys pack_keys_portable(const label_scan& s, Key* keys, std::uint64_t* visible) {
  packed_keys r;
  const std::uint64_t bg = 0x0101010101010101ULL * s.background;
  std::size_t v = 0;
  for (; v + 64 <= s.size; v += 64) {
    std::uint64_t bits = 0, vis = 0;
    for (int w = 0; w < 8; ++w) {
      const std::size_t at = v + 8 * static_cast<std::size_t>(w);
      const std::uint64_t differs = nonzero_bytes((load8(s.gt + at) ^ bg) | (load8(s.pred + at) ^ bg));
      std::uint64_t seen = 0xff;
      if (s.mask_a) seen &= nonzero_bytes(load8(s.mask_a + at));
      if (s.mask_b) seen &= nonzero_bytes(load8(s.mask_b + at));
      bits |= (differs & seen) << (8 * w);
      vis |= seen << (8 * w);
    }
    visible[v / 64] = vis;
    r.visible += static_cast<std::uint64_t>(std::popcount(vis));
    if (s.lane_visible)
      for (std::size_t l = 0; l < 64; ++l) s.lane_visible[l] += vis >> l & 1;
    for (; bits != 0; bits &= bits - 1)
      keys[r.count++] = voxel_key<Key>(s, v + static_cast<std::size_t>(std::countr_zero(bits)), r.invalid_label);
  }
  for (; v < s.size; ++v) {
    if (!is_visible(s, v)) continue;
    ++r.visible;
    if (s.lane_visible) ++s.lane_visible[v % 64];
    if (s.gt[v] != s.background || s.pred[v] != s.background) keys[r.count++] = voxel_key<Key>(s, v, r.invalid_label);
  }
  return r;
}

#if SPHEREOCC_LABEL_SCAN_AVX512
// Scratch of the AVX-512 form: the explicit voxels' gt, pred and cell bytes,
// each at least size + pack_slack long.
struct packed_bytes {
  std::uint8_t* gt = nullptr;
  std::uint8_t* pred = nullptr;
  std::uint8_t* cell = nullptr;
};

// Pass 1a with AVX-512: compresses the explicit voxels' bytes of the full
// blocks (the tail is left to the portable loop).
inline packed_keys pack_bytes_avx512(const label_scan& s, const packed_bytes& out, std::uint64_t* visible) {
  packed_keys r;
  const __m512i bg = _mm512_set1_epi8(static_cast<char>(s.background));
  const __m512i zero = _mm512_setzero_si512();
  // Per-lane visible counts in bytes, widened before they can overflow.
  __m512i lanes = zero;
  std::size_t since_flush = 0;
  auto flush = [&] {
    alignas(64) std::uint8_t bytes[64];
    _mm512_store_si512(bytes, lanes);
    for (std::size_t l = 0; l < 64; ++l) s.lane_visible[l] += bytes[l];
    lanes = zero;
    since_flush = 0;
  };
  std::size_t v = 0;
  for (; v + 64 <= s.size; v += 64) {
    const __m512i g = _mm512_loadu_si512(s.gt + v), p = _mm512_loadu_si512(s.pred + v);
    __mmask64 vis = ~__mmask64{0};
    if (s.mask_a) {
      const __m512i m = _mm512_loadu_si512(s.mask_a + v);
      vis &= _mm512_test_epi8_mask(m, m);
    }
    if (s.mask_b) {
      const __m512i m = _mm512_loadu_si512(s.mask_b + v);
      vis &= _mm512_test_epi8_mask(m, m);
    }
    const __mmask64 bits = vis & ~(_mm512_cmpeq_epi8_mask(g, bg) & _mm512_cmpeq_epi8_mask(p, bg));
    visible[v / 64] = vis;
    r.visible += static_cast<std::uint64_t>(std::popcount(vis));
    if (s.lane_visible) {
      lanes = _mm512_mask_sub_epi8(lanes, vis, lanes, _mm512_set1_epi8(-1));
      if (++since_flush == 255) flush();
    }
    // Compress in registers and store whole vectors: a compress straight to
    // memory is microcoded on Intel cores.
    _mm512_storeu_si512(out.gt + r.count, _mm512_maskz_compress_epi8(bits, g));
    _mm512_storeu_si512(out.pred + r.count, _mm512_maskz_compress_epi8(bits, p));
    __m512i cell = zero;
    if (s.block_cell && s.block_cell[v / 64] != mixed_block)
      cell =
          _mm512_add_epi8(_mm512_set1_epi8(static_cast<char>(s.block_cell[v / 64])), _mm512_loadu_si512(s.lane_cell));
    else if (s.cell) cell = _mm512_loadu_si512(s.cell + v);
    _mm512_storeu_si512(out.cell + r.count, _mm512_maskz_compress_epi8(bits, cell));
    r.count += static_cast<std::size_t>(std::popcount(bits));
  }
  if (s.lane_visible) flush();
  return r;
}

// Pass 1b with AVX-512: the 16-bit keys of n packed voxels, 64 at a time.
// Returns: whether a label is invalid.
// Precondition: cells · side² ≤ 65536; keys holds n + pack_slack entries.
inline bool keys_from_bytes_avx512(const packed_bytes& in, std::size_t n, std::uint8_t num_labels,
                                   std::uint16_t* keys) {
  const __m512i labels = _mm512_set1_epi8(static_cast<char>(num_labels));
  const __m512i all_ones = _mm512_set1_epi8(-1);
  const __m512i side = _mm512_set1_epi16(static_cast<short>(num_labels + 1));
  const __m512i side2 = _mm512_set1_epi16(static_cast<short>((num_labels + 1) * (num_labels + 1)));
  __mmask64 bad = 0;
  for (std::size_t e = 0; e < n; e += 64) {
    const __mmask64 live = n - e >= 64 ? ~__mmask64{0} : (__mmask64{1} << (n - e)) - 1;
    const __m512i g = _mm512_maskz_loadu_epi8(live, in.gt + e), p = _mm512_maskz_loadu_epi8(live, in.pred + e);
    const __m512i c = _mm512_maskz_loadu_epi8(live, in.cell + e);
    // Row and column: the label, num_labels for 255; anything else is invalid.
    const __mmask64 g255 = _mm512_cmpeq_epi8_mask(g, all_ones), p255 = _mm512_cmpeq_epi8_mask(p, all_ones);
    bad |= live & ~((_mm512_cmplt_epu8_mask(g, labels) | g255) & (_mm512_cmplt_epu8_mask(p, labels) | p255));
    const __m512i row = _mm512_mask_mov_epi8(g, g255, labels), col = _mm512_mask_mov_epi8(p, p255, labels);
    for (int half = 0; half < 2; ++half) {
      auto widen = [&](__m512i x) {
        return _mm512_cvtepu8_epi16(half ? _mm512_extracti64x4_epi64(x, 1) : _mm512_castsi512_si256(x));
      };
      const __m512i key = _mm512_add_epi16(
          _mm512_add_epi16(_mm512_mullo_epi16(widen(c), side2), _mm512_mullo_epi16(widen(row), side)), widen(col));
      _mm512_storeu_si512(keys + e + std::ptrdiff_t{32} * half, key);
    }
  }
  return bad != 0;
}
#endif

// Pass 1: packs the key of every visible explicit voxel in order. bytes is
// the AVX-512 form's scratch (unused by the portable one).
template <std::unsigned_integral Key, class Bytes>
packed_keys pack_keys(const label_scan& s, Key* keys, std::uint64_t* visible, const Bytes& bytes) {
#if SPHEREOCC_LABEL_SCAN_AVX512
  if constexpr (std::same_as<Key, std::uint16_t>) {
    packed_keys r = pack_bytes_avx512(s, bytes, visible);
    r.invalid_label = keys_from_bytes_avx512(bytes, r.count, s.num_labels, keys);
    // The tail through the portable loop, on pointers offset to its start.
    label_scan tail = s;
    const std::size_t full = s.size / 64 * 64;
    tail.gt += full;
    tail.pred += full;
    if (tail.mask_a) tail.mask_a += full;
    if (tail.mask_b) tail.mask_b += full;
    if (tail.cell) tail.cell += full;
    tail.size -= full;
    // Lanes are positions mod 64, and full is a multiple of 64.
    const packed_keys t = pack_keys_portable(tail, keys + r.count, visible + full / 64);
    return {r.count + t.count, r.visible + t.visible, r.invalid_label || t.invalid_label};
  }
#endif
  (void)bytes;
  return pack_keys_portable(s, keys, visible);
}

// Pass 2: counts n keys into table_copies copies of `size` counters each
// (counts holds table_copies · size), alternating between them.
// Precondition: every key < size, which pass 1 guarantees only when it found
// no invalid label.
template <std::unsigned_integral Key>
void count_keys(const Key* keys, std::size_t n, std::size_t size, std::uint32_t* counts) {
  static_assert(table_copies == 2);
  std::uint32_t* other = counts + size;
  std::size_t e = 0;
  for (; e + 4 <= n; e += 4) {
    ++counts[keys[e]];
    ++other[keys[e + 1]];
    ++counts[keys[e + 2]];
    ++other[keys[e + 3]];
  }
  for (; e < n; ++e) ++counts[keys[e]];
}

}  // namespace sphereocc::detail
