#pragma once
// Angles: pi, the degree conversions and the one angle wrap, for every module.
#include <cmath>

namespace kart {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

constexpr double deg_to_rad(double deg) { return deg * kDegToRad; }
constexpr double rad_to_deg(double rad) { return rad * kRadToDeg; }

/// The angle equal to `a` modulo 2 pi in [-pi, pi] (the nearest multiple of 2 pi taken away).
inline double wrap_pi(double a) { return std::remainder(a, kTwoPi); }

}  // namespace kart
