// The few type utilities that let one function body serve float, double and
// xsimd batches of them: a concept for the value types, the scalar type behind
// a batch, and a select() that is `?:` for scalars and xsimd::select for
// batches.
//
// SPHEREOCC_NO_SIMD (or an instruction set xsimd does not know) turns every
// batch entry point into its scalar loop; the maths is the same template.
#pragma once

#include <cmath>
#include <concepts>
#include <limits>
#include <type_traits>

#include <xsimd/xsimd.hpp>

#if defined(XSIMD_NO_SUPPORTED_ARCHITECTURE) || defined(SPHEREOCC_NO_SIMD)
#define SPHEREOCC_HAS_SIMD 0
#else
#define SPHEREOCC_HAS_SIMD 1
#endif

namespace sphereocc {

namespace detail {
template <class T>
struct scalar_of {
  using type = T;
};
#if SPHEREOCC_HAS_SIMD
template <class T, class A>
struct scalar_of<xsimd::batch<T, A>> {
  using type = T;
};
#endif
}  // namespace detail

// The scalar behind T: T itself, or the element type of an xsimd batch.
template <class T>
using scalar_t = typename detail::scalar_of<T>::type;

// A value the geometry templates compute with: float, double, long double, or
// an xsimd batch of float or double.
template <class T>
concept real_like = std::floating_point<scalar_t<T>> && std::is_arithmetic_v<scalar_t<T>>;

// Returns: `c ? a : b`, lane by lane for batches.
template <class C, class T>
constexpr T select(const C& c, const T& a, const T& b) {
  if constexpr (std::is_same_v<C, bool>) {
    return c ? a : b;
  } else {
    return xsimd::select(c, a, b);
  }
}

// Returns: true where v is neither NaN nor ±Inf (lane by lane for batches).
template <class T>
constexpr auto is_finite(const T& v) {
  using std::abs;
  return abs(v) <= T(std::numeric_limits<scalar_t<T>>::max());
}

}  // namespace sphereocc
