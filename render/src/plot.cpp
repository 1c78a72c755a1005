#include "internal/draw.hpp"

#include "calmride/core/constants.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <cstdio>
#include <limits>
#include <vector>

namespace calmride::render::internal {
namespace {

// A tick step of 1, 2 or 5 times a power of ten giving about `target` ticks,
// and at least three inside [lo, hi].
double nice_step(double lo, double hi, int target) {
  const double raw = (hi - lo) / target;
  if (!(raw > 0.0) || !std::isfinite(raw)) return 1.0;  // no usable range: tick_values draws at most one
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10.0 * power;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= raw) {
      step = m * power;
      break;
    }
  auto ticks = [&](double st) { return std::floor(hi / st) - std::ceil(lo / st) + 1.0; };
  for (int shrink = 0; shrink < 8 && ticks(step) < 3.0; ++shrink) {  // bounded: 0.4 or 0.5 per pass
    const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-9));
    step *= mantissa > 4.0 ? 0.4 : 0.5;  // 5 -> 2, 2 -> 1, 1 -> 0.5
  }
  return step;
}

// The multiples of `step` in [lo, hi]: at most 100, and none once adding a step
// no longer moves the value (a range far below the values' own precision).
std::vector<double> tick_values(double lo, double hi, double step) {
  std::vector<double> ticks;
  const double first = std::ceil(lo / step) * step;
  for (int i = 0; i < 100; ++i) {
    const double v = first + i * step;
    if (!(v <= hi + 1e-9 * step) || (i > 0 && v == ticks.back())) break;
    ticks.push_back(v);
  }
  return ticks;
}

std::string tick_label(double v, double step) {
  char buffer[32];
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buffer;
}

using Ticks = std::vector<std::pair<double, std::string>>;  // value, label

Ticks linear_ticks(double lo, double hi, double step) {
  Ticks t;
  for (double v : tick_values(lo, hi, step)) t.emplace_back(v, tick_label(v, step));
  return t;
}

// Ticks of a log axis whose range is [10^lo, 10^hi]: 1, 2, 5 x 10^k, or only
// the decades when the range spans more than four of them.
Ticks log_ticks(double lo, double hi) {
  Ticks t;
  const bool decades_only = hi - lo > 4.0;
  for (int k = static_cast<int>(std::floor(lo)); k <= static_cast<int>(std::ceil(hi)) && t.size() < 60; ++k)
    for (double m : {1.0, 2.0, 5.0}) {
      if (decades_only && m != 1.0) continue;
      const double v = m * std::pow(10.0, k), e = std::log10(v);
      if (e < lo - 1e-9 || e > hi + 1e-9) continue;
      char b[32];
      std::snprintf(b, sizeof b, "%g", v);
      t.emplace_back(v, b);
    }
  if (t.size() < 2) {  // less than a 1-2-5 step of range: linear ticks of the values
    const double a = std::pow(10.0, lo), b = std::pow(10.0, hi);
    t = linear_ticks(a, b, nice_step(a, b, 4));
  }
  return t;
}

void set(cairo_t* cr, const Colour& c) { cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a); }

void text(cairo_t* cr, const std::string& s, double x, double y, double align_x, double align_y) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - align_x * e.width - e.x_bearing, y - align_y * e.height - e.y_bearing);
  cairo_show_text(cr, s.c_str());
}

// A point the panel can place: finite, and positive on a log axis.
bool drawable(const Panel& panel, double x, double y) {
  return std::isfinite(x) && std::isfinite(y) && (!panel.log_y || y > 0.0);
}

// The plot area inside `rect` and the data ranges of the panel's series.
PanelFrame frame_of(const Panel& panel, const Rect& rect, double font) {
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min, y_min = x_min, y_max = -x_min;
  for (const Series& s : panel.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!drawable(panel, s.x[i], s.y[i])) continue;  // left out of the ranges
      const double y = panel.log_y ? std::log10(s.y[i]) : s.y[i];
      x_min = std::min(x_min, s.x[i]), x_max = std::max(x_max, s.x[i]);
      y_min = std::min(y_min, y), y_max = std::max(y_max, y);
    }
  if (!std::isfinite(x_min)) x_min = 0.0, x_max = 1.0, y_min = 0.0, y_max = 1.0;
  // Ranges too narrow to draw, relative to the values themselves too (1e18 + 1 is 1e18).
  if (x_max - x_min < 1e-12 * std::max(1.0, std::abs(x_min))) x_max = x_min + std::max(1.0, 1e-6 * std::abs(x_min));
  if (y_max - y_min < 1e-9 * std::max(1.0, std::abs(y_min))) {
    const double half = std::max(0.5, 1e-6 * std::abs(y_min));
    y_min -= half, y_max += half;
  }
  const double pad = 0.05 * (y_max - y_min);
  y_min -= pad, y_max += pad;
  PanelFrame f;
  f.area = {rect.x + 4.2 * font, rect.y + 1.8 * font, rect.w - 5.0 * font, rect.h - 4.4 * font};
  if (panel.equal_aspect && !panel.log_y) {  // widen the range that is short for its side, about its centre
    const double units_per_px = std::max((x_max - x_min) / f.area.w, (y_max - y_min) / f.area.h);
    const double cx = 0.5 * (x_min + x_max), cy = 0.5 * (y_min + y_max);
    x_min = cx - 0.5 * units_per_px * f.area.w, x_max = cx + 0.5 * units_per_px * f.area.w;
    y_min = cy - 0.5 * units_per_px * f.area.h, y_max = cy + 0.5 * units_per_px * f.area.h;
  }
  f.x_min = x_min, f.x_max = x_max, f.y_min = y_min, f.y_max = y_max, f.log_y = panel.log_y;
  return f;
}

// Frame, grid and tick labels.
void draw_axes(cairo_t* cr, const PanelFrame& f, double font) {
  cairo_set_line_width(cr, 1.0);
  const double x_step = nice_step(f.x_min, f.x_max, 6), y_step = nice_step(f.y_min, f.y_max, 4);
  cairo_set_font_size(cr, 0.85 * font);
  for (double v : tick_values(f.x_min, f.x_max, x_step)) {
    cairo_set_source_rgba(cr, 0, 0, 0, 0.12);
    cairo_move_to(cr, f.to_x(v), f.area.y);
    cairo_line_to(cr, f.to_x(v), f.area.y + f.area.h);
    cairo_stroke(cr);
    set(cr, palette::text);
    text(cr, tick_label(v, x_step), f.to_x(v), f.area.y + f.area.h + 0.35 * font, 0.5, 0.0);
  }
  for (const auto& [v, label] : f.log_y ? log_ticks(f.y_min, f.y_max) : linear_ticks(f.y_min, f.y_max, y_step)) {
    cairo_set_source_rgba(cr, 0, 0, 0, 0.12);
    cairo_move_to(cr, f.area.x, f.to_y(v));
    cairo_line_to(cr, f.area.x + f.area.w, f.to_y(v));
    cairo_stroke(cr);
    set(cr, palette::text);
    text(cr, label, f.area.x - 0.35 * font, f.to_y(v), 1.0, 0.5);
  }
  set(cr, palette::text);
  cairo_rectangle(cr, f.area.x, f.area.y, f.area.w, f.area.h);
  cairo_stroke(cr);
}

// Title above the plot area, x label below it, y label rotated to its left.
void draw_labels(cairo_t* cr, const Panel& panel, const Rect& rect, const PanelFrame& f, double font) {
  cairo_set_font_size(cr, font);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  text(cr, panel.title, f.area.x, rect.y + 0.2 * font, 0.0, 0.0);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 0.9 * font);
  text(cr, panel.x_label, f.area.x + f.area.w / 2.0, rect.y + rect.h - 0.1 * font, 0.5, 1.0);
  cairo_save(cr);
  cairo_translate(cr, rect.x + 0.2 * font, f.area.y + f.area.h / 2.0);
  cairo_rotate(cr, -core::kPi / 2.0);
  text(cr, panel.y_label, 0.0, 0.0, 0.5, 0.0);
  cairo_restore(cr);
}

// Colour, width and dash of a series' line.
void set_stroke(cairo_t* cr, const Series& s) {
  set(cr, s.colour);
  cairo_set_line_width(cr, s.width);
  const double dash[] = {4.0 * s.width, 3.0 * s.width}, dot[] = {1.0 * s.width, 2.0 * s.width};
  if (s.dashed)
    cairo_set_dash(cr, dash, 2, 0.0);
  else if (s.dotted)
    cairo_set_dash(cr, dot, 2, 0.0);
  else
    cairo_set_dash(cr, nullptr, 0, 0.0);
}

double marker_radius(const Series& s) { return std::max(2.2, 1.2 * s.width + 1.0); }  // device units

// A filled dot at each drawable point, in the series' colour.
void draw_markers(cairo_t* cr, const Panel& panel, const Series& s, const PanelFrame& f) {
  set(cr, s.colour);
  const double r = marker_radius(s);
  for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
    if (!drawable(panel, s.x[i], s.y[i])) continue;
    cairo_new_sub_path(cr);
    cairo_arc(cr, f.to_x(s.x[i]), f.to_y(s.y[i]), r, 0.0, 2.0 * core::kPi);
  }
  cairo_fill(cr);
}

// Curves, clipped to the plot area.
void draw_curves(cairo_t* cr, const Panel& panel, const PanelFrame& f) {
  cairo_save(cr);
  cairo_rectangle(cr, f.area.x, f.area.y, f.area.w, f.area.h);
  cairo_clip(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (const Series& s : panel.series) {
    if (s.x.empty()) continue;
    set_stroke(cr, s);
    bool pen_down = false;  // a non-finite point breaks the line (one series, several pieces)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!drawable(panel, s.x[i], s.y[i])) {
        pen_down = false;
        continue;
      }
      if (pen_down)
        cairo_line_to(cr, f.to_x(s.x[i]), f.to_y(s.y[i]));
      else
        cairo_move_to(cr, f.to_x(s.x[i]), f.to_y(s.y[i]));
      pen_down = true;
    }
    if (s.width > 0.0)
      cairo_stroke(cr);
    else
      cairo_new_path(cr);  // markers only (a zero-width stroke is a hairline in PDF)
    if (s.markers) draw_markers(cr, panel, s, f);
  }
  cairo_set_dash(cr, nullptr, 0, 0.0);
  cairo_restore(cr);
}

// Notes: a dot at the point and the text beside it, kept inside the plot area.
void draw_notes(cairo_t* cr, const Panel& panel, const PanelFrame& f, double font) {
  cairo_set_font_size(cr, 0.8 * font);
  for (const Note& n : panel.notes) {
    if (!drawable(panel, n.x, n.y)) continue;
    const double px = f.to_x(n.x), py = f.to_y(n.y);
    set(cr, palette::text);
    cairo_new_sub_path(cr);
    cairo_arc(cr, px, py, 2.0, 0.0, 2.0 * core::kPi);
    cairo_fill(cr);
    cairo_text_extents_t e;
    cairo_text_extents(cr, n.text.c_str(), &e);
    const bool left = px + 0.5 * font + e.x_advance > f.area.x + f.area.w;  // no room on the right
    const double tx = left ? px - 0.5 * font - e.x_advance : px + 0.5 * font;
    cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
    cairo_rectangle(cr, tx - 0.15 * font, py - 0.6 * font, e.x_advance + 0.3 * font, 1.2 * font);
    cairo_fill(cr);
    set(cr, palette::text);
    text(cr, n.text, tx, py, 0.0, 0.5);
  }
}

// Data points of the panel inside a device-space box.
std::size_t points_inside(const Panel& panel, const PanelFrame& f, const Rect& box) {
  std::size_t n = 0;
  for (const Series& s : panel.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!drawable(panel, s.x[i], s.y[i])) continue;
      const double px = f.to_x(s.x[i]), py = f.to_y(s.y[i]);
      n += px >= box.x && px <= box.x + box.w && py >= box.y && py <= box.y + box.h;
    }
  return n;
}

// One legend entry: a line sample and its label, starting at (x, y) (y: the row's centre).
void legend_entry(cairo_t* cr, const Series& s, double x, double y, double font) {
  set_stroke(cr, s);
  if (s.width > 0.0) {
    cairo_move_to(cr, x, y);
    cairo_line_to(cr, x + 1.9 * font, y);
    cairo_stroke(cr);
  }
  cairo_set_dash(cr, nullptr, 0, 0.0);
  if (s.markers) {
    cairo_arc(cr, x + 0.95 * font, y, marker_radius(s), 0.0, 2.0 * core::kPi);
    cairo_fill(cr);
  }
  set(cr, palette::text);
  text(cr, s.label, x + 2.3 * font, y, 0.0, 0.5);
}

// Width of a legend entry with this label at the legend's font (0.8 font).
double entry_width(cairo_t* cr, const std::string& label, double font) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, label.c_str(), &e);
  return e.x_advance + 2.3 * font;
}

// The legend's entries flowed into rows of `width` from (x, top), 1.1 font
// apart; drawn when `draw`. Returns the number of rows.
int legend_rows(cairo_t* cr, const Panel& panel, double x, double top, double width, double font, bool draw) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 0.8 * font);
  int rows = 1;
  double at = x;
  for (const Series& s : panel.series) {
    if (s.label.empty()) continue;
    const double w = entry_width(cr, s.label, font) + 0.8 * font;
    if (at > x && at + w > x + width) ++rows, at = x;
    if (draw) legend_entry(cr, s, at, top + 1.1 * font * (rows - 0.5), font);
    at += w;
  }
  return rows;
}

// The legend at `box` (legend_box's answer: nullopt for the title band).
void draw_legend(cairo_t* cr, const Panel& panel, const Rect& rect, const PanelFrame& f, const std::optional<Rect>& box,
                 double font) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 0.8 * font);
  if (!box) {  // one row in the title band, right-aligned
    double row_width = 0.0;
    for (const Series& s : panel.series)
      if (!s.label.empty()) row_width += entry_width(cr, s.label, font) + 0.8 * font;
    double x = f.area.x + f.area.w - row_width + 0.8 * font;
    for (const Series& s : panel.series) {
      if (s.label.empty()) continue;
      legend_entry(cr, s, x, rect.y + 0.75 * font, font);
      x += entry_width(cr, s.label, font) + 0.8 * font;
    }
    return;
  }
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, box->x, box->y, box->w, box->h);
  cairo_fill(cr);
  std::size_t row = 0;
  for (const Series& s : panel.series)
    if (!s.label.empty())
      legend_entry(cr, s, box->x + 0.3 * font, box->y + 0.15 * font + 1.1 * font * (static_cast<double>(row++) + 0.5),
                   font);
}

}  // namespace

std::optional<Rect> legend_box(cairo_t* cr, const Panel& panel, const PanelFrame& f, double font) {
  cairo_save(cr);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, font);
  cairo_text_extents_t title;
  cairo_text_extents(cr, panel.title.c_str(), &title);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 0.8 * font);
  double row_width = 0.0, widest = 0.0;
  std::size_t rows = 0;  // unlabelled series have no entry
  for (const Series& s : panel.series) {
    if (s.label.empty()) continue;
    ++rows;
    const double w = entry_width(cr, s.label, font);
    row_width += w + 0.8 * font;
    widest = std::max(widest, w);
  }
  cairo_restore(cr);
  if (title.x_advance + 1.5 * font + row_width <= f.area.w) return std::nullopt;
  const double row = 1.1 * font, box_w = widest + 0.9 * font, box_h = row * static_cast<double>(rows) + 0.3 * font;
  const double left = f.area.x + 0.3 * font, right = f.area.x + f.area.w - box_w - 0.3 * font;
  const double top = f.area.y + 0.3 * font, bottom = f.area.y + f.area.h - box_h - 0.3 * font;
  Rect best{right, top, box_w, box_h};
  std::size_t fewest = points_inside(panel, f, best);
  for (const Rect& corner :
       {Rect{left, top, box_w, box_h}, Rect{right, bottom, box_w, box_h}, Rect{left, bottom, box_w, box_h}}) {
    if (fewest == 0) break;
    const std::size_t n = points_inside(panel, f, corner);
    if (n < fewest) fewest = n, best = corner;
  }
  return best;
}

PanelFrame draw_panel(cairo_t* cr, const Panel& panel, const Rect& rect, double font) {
  cairo_save(cr);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  PanelFrame f = frame_of(panel, rect, font);
  std::optional<Rect> box = panel.legend ? legend_box(cr, panel, f, font) : std::nullopt;
  std::optional<double> rows_top;  // the legend in rows of its own above the plot area
  if (box && points_inside(panel, f, *box) > 0) {
    // First the range grows away from the box's corner until the data clear it.
    PanelFrame grown = f;
    const double reserve = (box->h + 0.6 * font) / f.area.h, span = f.y_max - f.y_min;
    std::optional<Rect> moved;
    if (reserve < 0.7) {
      if (box->y < f.area.y + f.area.h / 2.0)
        grown.y_max = f.y_min + span / (1.0 - reserve);
      else
        grown.y_min = f.y_max - span / (1.0 - reserve);
      moved = legend_box(cr, panel, grown, font);
    }
    if (moved && points_inside(panel, grown, *moved) == 0) {
      f = grown, box = moved;
    } else {  // a panel too short for that: the plot area gives up rows for the legend above it
      const double rows_h = 1.1 * font * legend_rows(cr, panel, f.area.x, f.area.y, f.area.w, font, false);
      if (rows_h < 0.5 * f.area.h) rows_top = f.area.y, f.area.y += rows_h, f.area.h -= rows_h, box.reset();
    }
  }
  draw_axes(cr, f, font);
  draw_labels(cr, panel, rect, f, font);
  draw_curves(cr, panel, f);
  draw_notes(cr, panel, f, font);
  if (rows_top)
    legend_rows(cr, panel, f.area.x, *rows_top, f.area.w, font, true);
  else if (panel.legend)
    draw_legend(cr, panel, rect, f, box, font);
  cairo_restore(cr);
  return f;
}

void draw_cursor(cairo_t* cr, const PanelFrame& f, double x, const Colour& c) {
  if (x < f.x_min || x > f.x_max) return;
  cairo_save(cr);
  set(cr, c);
  cairo_set_line_width(cr, 1.5);
  cairo_move_to(cr, f.to_x(x), f.area.y);
  cairo_line_to(cr, f.to_x(x), f.area.y + f.area.h);
  cairo_stroke(cr);
  cairo_restore(cr);
}

}  // namespace calmride::render::internal
