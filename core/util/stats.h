#pragma once
// Medians of samples (the input is taken by value and reordered; O(n) selection).
//   median:       the middle value; for an even count the mean of the two middle values.
//   upper_median: the value at index n / 2 of the sorted samples (no averaging).
// Both need a non-empty input (HOST3R_CHECK); callers choose what an empty sample means.
//   kNaN:         the value the metrics give a statistic without samples.
#include <limits>
#include <vector>

namespace host3r::core {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double median(std::vector<double> v);
double upper_median(std::vector<double> v);

}  // namespace host3r::core
