#include "calmride/render/figures.hpp"
#include "calmride/tracking/feasibility.hpp"

#include "internal/draw.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/output/files.hpp"

#include <cairo-pdf.h>
#include <cairo-svg.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>

namespace calmride::render {

using internal::draw_panel;
using internal::series;

std::string page_bytes(const std::vector<Panel>& panels, const std::string& title, const std::filesystem::path& path,
                       const std::vector<double>& heights) {
  const std::string ext = path.extension().string();
  const double page_w = 595.0, page_h = 842.0, scale = ext == ".png" ? 200.0 / 72.0 : 1.0;
  if (std::filesystem::is_directory(path))
    throw output::OutputError(path.string() + ": is a directory, cannot be replaced by a figure");
  std::string bytes;
  internal::Surface surface;
  if (ext == ".png")
    surface.reset(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, int(page_w * scale), int(page_h * scale)));
  else if (ext == ".svg")
    surface.reset(cairo_svg_surface_create_for_stream(internal::append_to_string, &bytes, page_w, page_h));
  else if (ext == ".pdf")
    surface.reset(cairo_pdf_surface_create_for_stream(internal::append_to_string, &bytes, page_w, page_h));
  else
    throw InputError(path.string(), "extension", ext, "expected png, svg or pdf");
  {
    const internal::Context context(cairo_create(surface.get()));
    cairo_t* cr = context.get();
    cairo_scale(cr, scale, scale);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, 11.0);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.12);
    cairo_text_extents_t extents;
    cairo_text_extents(cr, title.c_str(), &extents);
    if (extents.width > page_w - 60.0) cairo_set_font_size(cr, 11.0 * (page_w - 60.0) / extents.width);  // fit the page
    cairo_move_to(cr, 40.0, 28.0);
    cairo_show_text(cr, title.c_str());
    std::vector<double> share(panels.size(), 1.0);
    for (std::size_t i = 0; i < panels.size() && i < heights.size(); ++i) share[i] = heights[i];
    double total = 0.0;
    for (double h : share) total += h;
    double y = 38.0;
    for (std::size_t i = 0; i < panels.size(); ++i) {
      const double height = (page_h - 38.0 - 20.0) * share[i] / total;
      draw_panel(cr, panels[i], {30.0, y, page_w - 50.0, height - 4.0}, 8.0);
      y += height;
    }
  }
  cairo_surface_flush(surface.get());
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  if (ext == ".png") status = cairo_surface_write_to_png_stream(surface.get(), internal::append_to_string, &bytes);
  cairo_surface_finish(surface.get());
  if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_status(surface.get());
  surface.reset();
  if (status != CAIRO_STATUS_SUCCESS) throw output::OutputError(path.string() + ": cannot write the figure");
  return bytes;
}

void write_page(const std::vector<Panel>& panels, const std::string& title, const std::filesystem::path& path,
                const std::vector<double>& heights) {
  output::write_file_atomic(path, page_bytes(panels, title, path, heights));
}

namespace {

// The constraints the plan and the verdict work against, as grey dashed lines on
// the plan's time grid: speed bounds, the planner's lateral bounds, +-mu g, and
// the friction-use threshold. Panels: speed, a_x, a_y, a_w, offset, e_y, friction use.
void add_limits(const RunData& run, std::vector<Panel>& panels) {
  const Colour grey{0.45, 0.45, 0.45, 1.0};
  const std::vector<double>& t = run.planned.t;
  const double gap = std::nan("");
  auto band = [&](const std::function<double(std::size_t)>& upper, const std::function<double(std::size_t)>& lower) {
    std::vector<double> x(t), y;
    for (std::size_t k = 0; k < t.size(); ++k) y.push_back(upper(k));
    x.push_back(gap), y.push_back(gap);
    x.insert(x.end(), t.begin(), t.end());
    for (std::size_t k = 0; k < t.size(); ++k) y.push_back(lower(k));
    return std::make_pair(x, y);
  };
  auto add = [&](Panel& panel, const std::string& label,
                 const std::pair<std::vector<double>, std::vector<double>>& xy) {
    if (!panel.series.empty()) panel.series.push_back(series(label, xy.first, xy.second, grey, 0.9, true));
  };
  const std::vector<planner::PlanRow>& rows = run.plan.rows;
  if (run.route) {
    const scenarios::Route& route = *run.route;
    add(panels[0], "speed bounds",
        band([&](std::size_t k) { return route.v_max_at(rows[k].s); },
             [&](std::size_t k) { return route.v_min_at(rows[k].s); }));
    add(panels[4], "lateral bounds",
        band([&](std::size_t k) { return route.y_max_at(rows[k].s); },
             [&](std::size_t k) { return route.y_min_at(rows[k].s); }));
  }
  const double mu_g = run.vehicle.max_lateral_acceleration();
  for (std::size_t i : {std::size_t(1), std::size_t(2)})
    add(panels[i], "±μg", band([&](std::size_t) { return mu_g; }, [&](std::size_t) { return -mu_g; }));
  const double limit = tracking::FeasibilityThresholds{}.max_friction_use;
  add(panels[6], "verdict limit", {t, std::vector<double>(t.size(), limit)});
}

}  // namespace

void write_figure(const std::vector<RunData>& runs, const std::filesystem::path& path) {
  const Colour colours[][2] = {{palette::planned, palette::achieved},
                               {palette::third, palette::fourth},
                               {{0.6, 0.6, 0.1, 1}, {0.1, 0.6, 0.6, 1}},
                               {{0.4, 0.4, 0.4, 1}, {0.0, 0.0, 0.0, 1}}};
  const bool compare = runs.size() > 1;
  // Legend tags: "ms integral" style when that tells the runs apart, else the directory names.
  std::vector<std::string> tags;
  for (const RunData& run : runs)
    tags.push_back(std::string(planner::to_string(run.plan.objective)) + " " + planner::to_string(run.plan.mode));
  if (std::set<std::string>(tags.begin(), tags.end()).size() != tags.size())
    for (std::size_t r = 0; r < runs.size(); ++r) tags[r] = runs[r].name;
  std::vector<Panel> panels = {{"speed", "t (s)", "v (m/s)", {}, true},
                               {"longitudinal acceleration", "t (s)", "a_x (m/s²)", {}, true},
                               {"lateral acceleration", "t (s)", "a_y (m/s²)", {}, true},
                               {"frequency-weighted accelerations (planned)", "t (s)", "a_w (m/s²)", {}, true},
                               {"lateral offset from the lane centre", "t (s)", "y (m, + left)", {}, true},
                               {"lateral tracking error", "t (s)", "e_y (m)", {}, true},
                               {"friction use (largest wheel)", "t (s)", "|F| / (μ F_z)", {}, true},
                               {"predicted motion sickness incidence (IN1, one drive)", "t (s)", "MSI (%)", {}, true}};
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const RunData& run = runs[r];
    const Colour plan_c = colours[r % 4][0], real_c = colours[r % 4][1];
    const std::string tag = compare ? tags[r] + ": " : "";
    const TimeSeries &p = run.planned, &a = run.achieved;
    panels[0].series.push_back(series(tag + "planned", p.t, p.v, plan_c, 1.6));
    panels[1].series.push_back(series(tag + "planned", p.t, p.ax, plan_c, 1.4));
    panels[2].series.push_back(series(tag + "planned", p.t, p.ay, plan_c, 1.4));
    panels[3].series.push_back(series(tag + "a_x,w", p.t, p.ax_w, plan_c, 1.4));
    panels[3].series.push_back(series(tag + "a_y,w", p.t, p.ay_w, plan_c, 1.4, true));
    panels[4].series.push_back(series(tag + "planned", p.t, p.offset, plan_c, 1.4));
    panels[7].series.push_back(series(tag + "planned", p.msi_t, p.msi, plan_c, 1.4));
    if (!a.t.empty()) {
      panels[0].series.push_back(series(tag + "achieved", a.t, a.v, real_c, 1.0));
      panels[1].series.push_back(series(tag + "achieved", a.t, a.ax, real_c, 0.8));
      panels[2].series.push_back(series(tag + "achieved", a.t, a.ay, real_c, 0.8));
      if (!a.offset.empty()) panels[4].series.push_back(series(tag + "achieved", a.t, a.offset, real_c, 1.0));
      panels[5].series.push_back(series(tag + "achieved", a.t, a.lat_error, real_c, 1.0));
      panels[6].series.push_back(series(tag + "achieved", a.t, a.friction_use, real_c, 1.0));
      panels[7].series.push_back(series(tag + "achieved", a.msi_t, a.msi, real_c, 1.0));
    }
  }
  add_limits(runs.front(), panels);
  panels.erase(std::remove_if(panels.begin(), panels.end(), [](const Panel& p) { return p.series.empty(); }),
               panels.end());

  std::string title = runs.front().plan.scenario + ": ";
  for (std::size_t r = 0; r < runs.size(); ++r)
    title += (r ? " vs " : "") + runs[r].name +
             (compare ? ""
                      : std::string(" (") + planner::to_string(runs[r].plan.objective) + ", " +
                            planner::to_string(runs[r].plan.mode) + ")");
  write_page(panels, title, path);
}

void write_route_figure(const scenarios::Route& route, const std::filesystem::path& path) {
  Panel map{"map (equal scale): " + route.scenario().name, "x (m, east)", "y (m, north)", {}, true};
  map.equal_aspect = true;
  Panel speed{"speed bounds along the route", "distance s (m)", "speed (km/h)", {}, true};
  Panel curvature{
      "curvature of the centre line (+ left; T: turns as numbered on the map)", "distance s (m)", "κ (1/m)", {}, true};
  Series centre{"centre line", {}, {}, palette::text, 1.2, false},
      left_edge{"lane edges", {}, {}, {0.45, 0.45, 0.45, 1}, 0.8, false},
      right_edge = left_edge, left_bound{"planner's lateral bounds", {}, {}, palette::planned, 0.8, true},
      right_bound = left_bound;
  right_edge.label.clear(), right_bound.label.clear();
  Series v_max{"upper bound", {}, {}, palette::planned, 1.4, false},
      v_min{"lower bound", {}, {}, palette::achieved, 1.4, true};
  Series kappa{"κ", {}, {}, palette::text, 1.2, false};
  const double step = std::min(1.0, route.length() / 2000.0);
  for (double s = 0.0;; s = std::min(route.length(), s + step)) {
    const scenarios::CentrePoint c = route.at(s);
    const Eigen::Vector2d p = c.position(), n = c.left_normal();
    const double half_lane = 0.5 * route.lane_width_at(s), bound = route.y_max_at(s), bound_right = -route.y_min_at(s);
    auto push = [](Series& ser, const Eigen::Vector2d& q) { ser.x.push_back(q.x()), ser.y.push_back(q.y()); };
    push(centre, p), push(left_edge, p + half_lane * n), push(right_edge, p - half_lane * n);
    push(left_bound, p + bound * n), push(right_bound, p - bound_right * n);
    v_max.x.push_back(s), v_max.y.push_back(route.v_max_at(s) * 3.6), v_min.x.push_back(s),
        v_min.y.push_back(route.v_min_at(s) * 3.6);
    kappa.x.push_back(s), kappa.y.push_back(c.curvature);
    if (s >= route.length()) break;
  }
  Series stations{"every 10th station", {}, {}, palette::text, 0.0, false};
  stations.markers = true;
  for (std::size_t k = 0; k < route.stations().size(); k += 10)
    stations.x.push_back(route.stations()[k].centre.x), stations.y.push_back(route.stations()[k].centre.y);
  map.series = {left_edge, right_edge, left_bound, right_bound, centre, stations};
  speed.series = {v_max, v_min};
  curvature.series = {kappa};
  const scenarios::RouteSummary summary = route.summary();
  int index = 0;
  for (const scenarios::Turn& t : summary.turns) {
    char b[96];
    std::snprintf(b, sizeof b, "T%d %s %.0f°, R %.0f m", ++index, t.angle > 0 ? "left" : "right",
                  std::abs(t.angle) / core::kDegree, t.min_radius);
    const double mid = 0.5 * (t.s_begin + t.s_end);
    map.notes.push_back({route.at(mid).x, route.at(mid).y, "T" + std::to_string(index)});
    curvature.notes.push_back({mid, route.at(mid).curvature, b});
  }
  // Roundabouts: the middle of the primitives that belong to each.
  std::map<int, std::pair<double, double>> roundabouts;  // index -> s range
  double s0 = 0.0;
  for (const scenarios::Primitive& p : route.scenario().primitives) {
    if (p.roundabout >= 0) {
      auto [it, fresh] = roundabouts.try_emplace(p.roundabout, s0, s0 + p.length);
      if (!fresh) it->second.second = s0 + p.length;
    }
    s0 += p.length;
  }
  for (const auto& [i, range] : roundabouts) {
    const scenarios::CentrePoint c = route.at(0.5 * (range.first + range.second));
    map.notes.push_back({c.x, c.y, "roundabout " + std::to_string(i + 1)});
    curvature.notes.push_back({0.5 * (range.first + range.second), 0.0, "roundabout " + std::to_string(i + 1)});
  }
  map.notes.push_back({route.at(0.0).x, route.at(0.0).y, "start"});
  map.notes.push_back({route.at(route.length()).x, route.at(route.length()).y, "end"});
  char title[160];
  std::snprintf(title, sizeof title, "route %s: %.0f m, %d left and %d right turns, %d roundabout%s, %zu stations",
                route.scenario().name.c_str(), summary.length, summary.left_turns, summary.right_turns,
                summary.roundabouts, summary.roundabouts == 1 ? "" : "s", summary.stations);
  write_page({map, speed, curvature}, title, path, {2.2, 0.9, 1.2});
}

void write_fusion_figure(const drives::DriveLog& log, const drives::Reconstruction& fused,
                         const std::filesystem::path& path) {
  output::write_file_atomic(path, fusion_figure(log, fused, path));
}

std::string fusion_figure(const drives::DriveLog& log, const drives::Reconstruction& fused,
                          const std::filesystem::path& path) {
  std::vector<double> gx, gy, gt, gs;
  for (const drives::DriveLog::GpsFix& f : log.gps)
    if (f.valid) gx.push_back(f.x), gy.push_back(f.y), gt.push_back(f.t), gs.push_back(f.speed);
  std::vector<double> it, iax, iay, speed;
  for (const drives::DriveLog::ImuSample& s : log.imu) it.push_back(s.t), iax.push_back(s.ax), iay.push_back(s.ay);
  for (std::size_t i = 0; i < fused.t.size(); ++i) speed.push_back(std::hypot(fused.vx[i], fused.vy[i]));
  Series gps_points = series("GPS fixes (valid)", gx, gy, palette::achieved, 0.8);
  std::vector<Panel> panels = {
      {"path: east (m) vs north (m)",
       "x (m)",
       "y (m)",
       {gps_points,
        series("IMU dead reckoning", fused.dead_reckoning_x, fused.dead_reckoning_y, palette::fourth, 1.0, true),
        series("fused (Kalman)", fused.x, fused.y, palette::planned, 1.4)},
       true},
      {"speed",
       "t (s)",
       "v (m/s)",
       {series("GPS", gt, gs, palette::achieved, 1.0), series("fused", fused.t, speed, palette::planned, 1.4)},
       true},
      {"longitudinal acceleration",
       "t (s)",
       "a_x (m/s²)",
       {series("IMU", it, iax, palette::achieved, 0.6), series("fused", fused.t, fused.ax, palette::planned, 1.2)},
       true},
      {"lateral acceleration",
       "t (s)",
       "a_y (m/s²)",
       {series("IMU", it, iay, palette::achieved, 0.6), series("fused", fused.t, fused.ay, palette::planned, 1.2)},
       true}};
  return page_bytes(panels, "human drive: raw (GPS, IMU) vs fused", path);
}

}  // namespace calmride::render
