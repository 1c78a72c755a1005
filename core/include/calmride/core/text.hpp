#pragma once
// Number formatting for reports printed to people.
#include <cstdio>
#include <string>

namespace calmride::core {

// value with `decimals` digits after the point ("%.*f").
inline std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

}  // namespace calmride::core
