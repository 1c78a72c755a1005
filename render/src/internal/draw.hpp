#pragma once
// Internal: Cairo drawing of plot panels, and owners of Cairo objects.
#include "calmride/render/plot.hpp"

#include <cairo.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace calmride::render::internal {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

// A cairo write function appending to the std::string at `closure`: figures and
// frames are encoded in memory, then written by output's atomic writer (never
// through a name someone could plant a link at).
inline cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

// A Cairo ARGB32 surface over caller-owned pixels (not copied).
inline Surface surface_over(unsigned char* pixels, int width, int height, int stride) {
  return Surface(cairo_image_surface_create_for_data(pixels, CAIRO_FORMAT_ARGB32, width, height, stride));
}

// Draws `panel` into `rect` (device units) with fonts scaled by `font_size`;
// returns the mapping of its plot area. Axis ranges: the data's, padded 5%,
// on "nice" tick steps.
PanelFrame draw_panel(cairo_t* cr, const Panel& panel, const Rect& rect, double font_size);
// Where draw_panel puts the legend: nullopt for one row in the title band (when
// it fits beside the title), else a box inside the plot area in the corner that
// covers the fewest data points (top right first on ties).
std::optional<Rect> legend_box(cairo_t* cr, const Panel& panel, const PanelFrame& frame, double font_size);

// A vertical line at data x across the panel's plot area.
void draw_cursor(cairo_t* cr, const PanelFrame& frame, double x, const Colour& colour);

inline Series series(const std::string& label, const std::vector<double>& x, const std::vector<double>& y, Colour c,
                     double width, bool dashed = false) {
  return {label, x, y, c, width, dashed};
}

}  // namespace calmride::render::internal
