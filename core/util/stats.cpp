#include "core/util/stats.h"

#include <algorithm>
#include <cstddef>

#include "core/util/check.h"

namespace host3r::core {

double upper_median(std::vector<double> v) {
  HOST3R_CHECK_MSG(!v.empty(), "median of an empty sample");
  const auto mid = static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[static_cast<size_t>(mid)];
}

double median(std::vector<double> v) {
  HOST3R_CHECK_MSG(!v.empty(), "median of an empty sample");
  const auto mid = static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  const double hi = v[static_cast<size_t>(mid)];
  if (v.size() % 2 == 1) return hi;
  // After the selection the lower half holds the smaller values: its maximum is the other middle.
  const double lo = *std::max_element(v.begin(), v.begin() + mid);
  return 0.5 * (lo + hi);
}

}  // namespace host3r::core
