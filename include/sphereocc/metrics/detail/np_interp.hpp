// numpy's interp, linspace and the devkit's cummean, as the nuScenes
// detection protocol uses them (numpy _core/src/multiarray/compiled_base.c
// arr_interp; numpy/_core/function_base.py linspace; nuscenes-devkit
// eval/common/utils.py cummean). The same operations in the same order, so
// ties in xp and exact hits behave as in numpy.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

namespace sphereocc::detail {

// Returns: np.interp(x, xp, fp, left, right) for one x: NaN for NaN x; left
// below xp[0], right above xp[n-1]; otherwise with j the last index with
// xp[j] <= x (numpy's binary_search_with_guess on a sorted xp, repeated
// values included): fp[j] when j = n-1 or xp[j] = x, else
// slope · (x − xp[j]) + fp[j] with slope = (fp[j+1] − fp[j]) / (xp[j+1] − xp[j]),
// retried from the right end when that is NaN.
// Precondition: xp sorted ascending, xp.size() == fp.size() > 0.
inline double np_interp(double x, std::span<const double> xp, std::span<const double> fp, double left, double right) {
  const std::size_t n = xp.size();
  if (std::isnan(x)) return x;
  if (x > xp[n - 1]) return right;
  if (x < xp[0]) return left;
  const std::size_t j = static_cast<std::size_t>(std::upper_bound(xp.begin(), xp.end(), x) - xp.begin()) - 1;
  if (j == n - 1 || xp[j] == x) return fp[j];
  const double slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]);
  double r = slope * (x - xp[j]) + fp[j];
  if (std::isnan(r)) {
    r = slope * (x - xp[j + 1]) + fp[j + 1];
    if (std::isnan(r) && fp[j] == fp[j + 1]) r = fp[j];
  }
  return r;
}

// Returns: np.linspace(0, 1, n): k · (1 / (n − 1)), the last exactly 1.
// Precondition: n >= 2.
inline std::vector<double> unit_linspace(std::size_t n) {
  std::vector<double> out(n);
  const double step = 1.0 / static_cast<double>(n - 1);
  for (std::size_t k = 0; k < n; ++k) out[k] = static_cast<double>(k) * step;
  out[n - 1] = 1.0;
  return out;
}

// Returns: the devkit's cummean: all ones when every value is NaN; else the
// running mean of the non-NaN values (np.nancumsum / running count), 0
// while no value has been seen.
inline std::vector<double> cummean(std::span<const double> x) {
  std::vector<double> out(x.size());
  if (std::all_of(x.begin(), x.end(), [](double v) { return std::isnan(v); })) {
    std::fill(out.begin(), out.end(), 1.0);
    return out;
  }
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isnan(x[i])) {
      sum += x[i];
      ++count;
    }
    out[i] = count ? sum / static_cast<double>(count) : 0.0;
  }
  return out;
}

}  // namespace sphereocc::detail
