#pragma once
// The project's one set of angle constants and conversions (radians inside, degrees in
// options, files and reports: shared/design/ARCHITECTURE.md "Conventions").
#include <numbers>

namespace host3r::core {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// deg * pi / 180 and rad * 180 / pi, evaluated in that order (not as one product with the
// constants above), so a call gives the same bits as the expression written out.
constexpr double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / std::numbers::pi; }

}  // namespace host3r::core
