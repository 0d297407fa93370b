// Row-major matrix products on Eigen, the one place the runtime multiplies
// matrices. Every convolution and linear reduces to gemm() on tiles whose
// size depends on the problem, never on the thread count, so results are
// bit-identical at any number of threads.
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace sphereocc::rt::kernels {

using row_major = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using matrix_view = Eigen::Map<row_major, Eigen::Unaligned, Eigen::OuterStride<>>;
using const_matrix_view = Eigen::Map<const row_major, Eigen::Unaligned, Eigen::OuterStride<>>;

// C[m × n] (row stride ldc) = A[m × k] (lda) · B[k × n] (ldb), plus C's
// previous contents when accumulate. Single-threaded: callers split the work.
inline void gemm(std::int64_t m, std::int64_t n, std::int64_t k, const float* a, std::int64_t lda, const float* b,
                 std::int64_t ldb, float* c, std::int64_t ldc, bool accumulate) {
  if (m == 0 || n == 0) return;
  matrix_view cm(c, m, n, Eigen::OuterStride<>(ldc));
  if (k == 0) {
    if (!accumulate) cm.setZero();
    return;
  }
  const const_matrix_view am(a, m, k, Eigen::OuterStride<>(lda));
  const const_matrix_view bm(b, k, n, Eigen::OuterStride<>(ldb));
  if (accumulate)
    cm.noalias() += am * bm;
  else
    cm.noalias() = am * bm;
}

}  // namespace sphereocc::rt::kernels
