#pragma once
// Physical and mathematical constants, spelled once.
namespace calmride::core {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;
inline constexpr double kDegree = kPi / 180.0;  // rad per degree
inline constexpr double kGravity = 9.80665;     // m/s^2, standard gravity
// m: farthest plausible coordinate (10 000 km); beyond it doubles lose the millimetre.
inline constexpr double kMaxCoordinate = 1e7;
// Routes at most 1000 km long and 200 000 stations: keeps problem sizes sane.
inline constexpr double kMaxRouteLength = 1e6;  // m
inline constexpr double kMaxStations = 2e5;

}  // namespace calmride::core
