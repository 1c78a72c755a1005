#pragma once
// Line plots as values: panels with series, titles, labels and legends, drawn
// (by Cairo, inside render) into the video overlay and the static figures.

#include <cmath>
#include <string>
#include <vector>

namespace calmride::render {

struct Colour {
  double r = 0, g = 0, b = 0, a = 1;
};

struct Series {
  std::string label;
  std::vector<double> x, y;
  Colour colour;
  double width = 1.5;  // device units; 0: no line (markers only)
  bool dashed = false;
  bool dotted = false;   // (dashed wins when both are set)
  bool markers = false;  // a dot at every data point
};

// A text label at a data point (drawn with a small dot there).
struct Note {
  double x = 0, y = 0;
  std::string text;
};

struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  bool legend = true;
  bool log_y = false;         // logarithmic y axis (non-positive values are not drawn)
  bool equal_aspect = false;  // one data unit as long on both axes (maps)
  std::vector<Note> notes = {};
};

struct Rect {
  double x = 0, y = 0, w = 0, h = 0;
};

// Data-to-device mapping of a panel's plot area, for cursors and tests.
struct PanelFrame {
  Rect area;                                          // the plot area inside the axes
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // with log_y: y_min and y_max are log10 of the range
  bool log_y = false;
  double to_x(double x) const { return area.x + (x - x_min) / (x_max - x_min) * area.w; }
  double to_y(double y) const {
    return area.y + area.h - ((log_y ? std::log10(y) : y) - y_min) / (y_max - y_min) * area.h;
  }
};

// Colours used across calmride's figures.
namespace palette {
inline constexpr Colour planned{0.12, 0.35, 0.80, 1.0};
inline constexpr Colour achieved{0.93, 0.45, 0.05, 1.0};
inline constexpr Colour third{0.20, 0.60, 0.25, 1.0};
inline constexpr Colour fourth{0.55, 0.25, 0.65, 1.0};
inline constexpr Colour text{0.10, 0.10, 0.12, 1.0};
}  // namespace palette

}  // namespace calmride::render
