#pragma once
// Text for reports printed to people and for free-text cells of our files.
#include <cstdio>
#include <string>

namespace calmride::core {

// value with `decimals` digits after the point ("%.*f").
inline std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

// `text` on one line for a message or a CSV cell: line breaks become spaces,
// commas semicolons, and more than 200 characters end in "...".
inline std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r' || c == ',') c = c == ',' ? ';' : ' ';
  return text.size() > 200 ? text.substr(0, 200) + "..." : text;
}

}  // namespace calmride::core
