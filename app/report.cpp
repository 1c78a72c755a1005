#include "report.hpp"

#include "calmride/output/files.hpp"
#include "calmride/render/figures.hpp"
#include "calmride/render/plot.hpp"
#include "calmride/render/video.hpp"
#include "calmride/core/input_error.hpp"
#include "sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace calmride::sweep {
namespace fs = std::filesystem;
using render::Colour;
using render::Panel;
using render::Series;

namespace {

struct Point {
  double t, d_ms, d_ma, peak_ax, peak_ay, peak_a, step_median, step_p99, ts;
  double msi;  // % after 30 laps of the planned motion (NaN for sweeps from before it existed)
};

Colour colour_for(std::size_t i) {
  static const Colour colours[] = {{0.12, 0.35, 0.80, 1}, {0.93, 0.45, 0.05, 1}, {0.20, 0.60, 0.25, 1}, {0.55, 0.25, 0.65, 1},
                                   {0.80, 0.15, 0.15, 1}, {0.10, 0.60, 0.65, 1}, {0.55, 0.45, 0.10, 1}, {0.45, 0.45, 0.45, 1},
                                   {0.85, 0.40, 0.65, 1}, {0.0, 0.0, 0.0, 1}};
  return colours[i % 10];
}

// One colour per objective in every figure: MS blue, MA orange (as `plot` draws them).
Colour objective_colour(const std::string& objective) { return objective == "ma" ? render::palette::achieved : render::palette::planned; }

double Point::*metric_of(const std::string& objective) { return objective == "ms" ? &Point::d_ms : &Point::d_ma; }
double metric(const Point& p, const std::string& objective) { return p.*metric_of(objective); }

// A positive field at travel time t on a curve sorted by time, interpolating its log linearly; NaN outside it.
double at_time(const std::vector<Point>& curve, double t, double Point::*field) {
  for (std::size_t i = 0; i + 1 < curve.size(); ++i)
    if (t >= curve[i].t && t <= curve[i + 1].t) {
      const double u = (t - curve[i].t) / (curve[i + 1].t - curve[i].t);
      const double a = curve[i].*field, b = curve[i + 1].*field;
      return std::exp(std::log(a) + u * (std::log(b) - std::log(a)));
    }
  return std::nan("");
}

std::string f2(double v) {
  if (std::isnan(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}
std::string pct(double v) {
  if (std::isnan(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%+.1f%%", v);
  return b;
}


// The integral planner's trade-off figure and, with both objectives, their
// differences at equal travel time.
std::string integral_section(const std::map<std::string, std::vector<Point>>& integral, const fs::path& out, ReportFiles& files) {
  std::string md;
  if (integral.empty()) return md;
  std::vector<Panel> panels = {{"D_MS vs travel time (integral)", "travel time T (s)", "D_MS (m²/s³)", {}, true},
                               {"D_MA vs travel time (integral)", "travel time T (s)", "D_MA (m²/s³)", {}, true}};
  for (const auto& [objective, curve] : integral) {
    Series ms{objective + " plan", {}, {}, objective_colour(objective), 1.6, false}, ma = ms;
    for (const Point& p : curve) ms.x.push_back(p.t), ms.y.push_back(p.d_ms), ma.x.push_back(p.t), ma.y.push_back(p.d_ma);
    panels[0].series.push_back(ms);
    panels[1].series.push_back(ma);
  }
  const fs::path f = out / "figure_integral_tradeoff.png";
  render::write_page(panels, "integral planner: comfort vs travel time", f);
  files.files.push_back(f);
  md += "## Integral: MS vs MA\n\n![trade-off](figure_integral_tradeoff.png)\n\n";
  if (integral.count("ms") && integral.count("ma")) {
    md += "At equal travel time (log-linear interpolation between the runs; MSI: predicted sickness incidence, IN1, after 30 laps "
          "of the planned motion):\n\n| T (s) | D_MS of MS | D_MS of MA | MS lower by | D_MA of MS | D_MA of MA | MA lower by | "
          "MSI of MS (%) | MSI of MA (%) | MS lower by |\n|---|---|---|---|---|---|---|---|---|---|\n";
    const auto &ms = integral.at("ms"), &ma = integral.at("ma");
    const double lo = std::max(ms.front().t, ma.front().t), hi = std::min(ms.back().t, ma.back().t);
    for (double t = std::ceil(lo / 5.0) * 5.0; t <= hi; t += 5.0) {
      const double a = at_time(ms, t, &Point::d_ms), b = at_time(ma, t, &Point::d_ms);
      const double c2 = at_time(ms, t, &Point::d_ma), d = at_time(ma, t, &Point::d_ma);
      const double e = at_time(ms, t, &Point::msi), g = at_time(ma, t, &Point::msi);
      md += "| " + f2(t) + " | " + f2(a) + " | " + f2(b) + " | " + pct(100.0 * (1.0 - a / b)) + " | " + f2(c2) + " | " + f2(d) +
            " | " + pct(100.0 * (1.0 - d / c2)) + " | " + f2(e) + " | " + f2(g) + " | " + pct(100.0 * (1.0 - e / g)) + " |\n";
    }
    md += "\n";
  }
  return md;
}

// One objective's receding-horizon configurations against the integral planner
// of the same objective: figure and table.
std::string receding_section(const std::string& objective, const std::map<std::pair<double, double>, std::vector<Point>>& configs,
                             const std::map<std::string, std::vector<Point>>& integral, const fs::path& out, ReportFiles& files) {
  std::string md;
  const bool ms_metric = objective == "ms";
  double Point::*field = metric_of(objective);
  std::vector<Panel> panels = {{std::string(ms_metric ? "D_MS" : "D_MA") + " vs travel time, objective " + objective, "travel time T (s)",
                                std::string(ms_metric ? "D_MS" : "D_MA") + " (m²/s³)", {}, true},
                               {"step solve time p99 vs Ts (dashed: the real-time threshold Ts)", "Ts (s)", "p99 (ms)", {}, true}};
  std::size_t c = 0;
  if (integral.count(objective)) {
    Series s{"integral", {}, {}, {0, 0, 0, 1}, 2.2, false};
    for (const Point& p : integral.at(objective)) s.x.push_back(p.t), s.y.push_back(metric(p, objective));
    panels[0].series.push_back(s);
  }
  std::map<double, Series> p99_by_tp;
  md += "## Receding horizon, objective " + objective + "\n\n![" + objective + "](figure_receding_" + objective +
        ".png)\n\n| Tp (s) | Ts (s) | T (s) | D | loss vs integral at T | MSI, 30 laps (%) | peak ax | peak ay | peak a | step median (ms) | "
        "step p99 (ms) | Ts / p99 |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [key, curve] : configs) {
    char label[64];
    std::snprintf(label, sizeof label, "Tp %g, Ts %g", key.first, key.second);
    Series s{label, {}, {}, colour_for(c++), 1.2, key.second < 0.15};
    for (const Point& p : curve) {
      s.x.push_back(p.t), s.y.push_back(metric(p, objective));
      const double ref = integral.count(objective) ? at_time(integral.at(objective), p.t, field) : std::nan("");
      md += "| " + f2(key.first) + " | " + f2(key.second) + " | " + f2(p.t) + " | " + f2(metric(p, objective)) + " | " +
            pct(100.0 * (metric(p, objective) / ref - 1.0)) + " | " + f2(p.msi) + " | " + f2(p.peak_ax) + " | " + f2(p.peak_ay) + " | " + f2(p.peak_a) +
            " | " + f2(p.step_median) + " | " + f2(p.step_p99) + " | " + f2(key.second * 1000.0 / p.step_p99) + " |\n";
    }
    panels[0].series.push_back(s);
    double worst = 0.0;
    for (const Point& p : curve) worst = std::max(worst, p.step_p99);
    Series& tp = p99_by_tp.try_emplace(key.first, Series{"Tp " + f2(key.first) + " s", {}, {}, colour_for(p99_by_tp.size()), 1.6, false}).first->second;
    tp.x.push_back(key.second), tp.y.push_back(worst);
  }
  for (auto& [tp, s] : p99_by_tp) panels[1].series.push_back(s);
  Series threshold{"Ts (real time)", {0.1, 0.5}, {100.0, 500.0}, {0.8, 0.1, 0.1, 1}, 1.0, true};
  panels[1].series.push_back(threshold);
  const fs::path f = out / ("figure_receding_" + objective + ".png");
  render::write_page(panels, "receding horizon, objective " + objective, f);
  files.files.push_back(f);
  md += "\n";
  return md;
}

}  // namespace

ReportFiles write_report(const fs::path& dir, const fs::path& out) {
  const std::vector<nlohmann::json> results = read_results(dir);
  if (results.empty()) throw InputError(dir.string(), "runs", "", "no results here (is it a sweep directory?)");
  output::prepare_directory(out);
  ReportFiles files;
  std::map<std::string, std::vector<Point>> integral;                               // objective -> curve
  std::map<std::string, std::map<std::pair<double, double>, std::vector<Point>>> rh;  // objective -> (tp, ts) -> curve
  for (const nlohmann::json& r : results) {
    if (r.value("status", "") == "failed" || !r.contains("travel_time_s")) continue;
    ++files.runs;
    const Point p{r["travel_time_s"].get<double>(), r["d_ms"].get<double>(), r["d_ma"].get<double>(), r["peak_ax"].get<double>(),
                  r["peak_ay"].get<double>(), r["peak_a"].get<double>(), r.value("step_ms_median", 0.0), r.value("step_ms_p99", 0.0),
                  r.value("ts", 0.0), r.value("msi_30_laps", std::nan(""))};
    const std::string objective = r["objective"].get<std::string>();
    if (r["mode"] == "rh") rh[objective][{r["tp"].get<double>(), r["ts"].get<double>()}].push_back(p);
    else integral[objective].push_back(p);
  }
  auto by_time = [](std::vector<Point>& v) { std::sort(v.begin(), v.end(), [](const Point& a, const Point& b) { return a.t < b.t; }); };
  for (auto& [o, v] : integral) by_time(v);
  for (auto& [o, m] : rh)
    for (auto& [k, v] : m) by_time(v);

  std::string md = "# Study report\n\nFrom `" + dir.string() + "` (" + std::to_string(files.runs) + " runs with results).\n\n";
  md += integral_section(integral, out, files);
  for (const auto& [objective, configs] : rh) md += receding_section(objective, configs, integral, out, files);
  output::write_file_atomic(out / "report.md", md);
  files.files.push_back(out / "report.md");
  return files;
}

nlohmann::json compare_drive(const fs::path& dir, double travel_time, double d_ms, double d_ma, const fs::path& out) {
  std::map<std::string, std::vector<Point>> integral;
  for (const nlohmann::json& r : read_results(dir))
    if (r.value("status", "") != "failed" && r.contains("travel_time_s") && r["mode"] == "integral")
      integral[r["objective"].get<std::string>()].push_back({r["travel_time_s"].get<double>(), r["d_ms"].get<double>(),
                                                            r["d_ma"].get<double>(), 0, 0, 0, 0, 0, 0, 0});
  if (integral.empty()) throw InputError(dir.string(), "runs", "", "no integral planner results to compare with");
  std::vector<Panel> panels = {{"D_MS vs travel time", "travel time T (s)", "D_MS (m²/s³)", {}, true},
                               {"D_MA vs travel time", "travel time T (s)", "D_MA (m²/s³)", {}, true}};
  nlohmann::json out_json = nlohmann::json::object();
  std::size_t c = 0;
  for (auto& [objective, curve] : integral) {
    std::sort(curve.begin(), curve.end(), [](const Point& a, const Point& b) { return a.t < b.t; });
    Series ms{objective + " planner (integral)", {}, {}, colour_for(c), 1.6, false}, ma = ms;
    for (const Point& p : curve) ms.x.push_back(p.t), ms.y.push_back(p.d_ms), ma.x.push_back(p.t), ma.y.push_back(p.d_ma);
    panels[0].series.push_back(ms);
    panels[1].series.push_back(ma);
    ++c;
    const double plan_ms = at_time(curve, travel_time, &Point::d_ms), plan_ma = at_time(curve, travel_time, &Point::d_ma);
    auto number_or_null = [](double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); };
    out_json[objective] = {{"d_ms_at_drive_time", number_or_null(plan_ms)}, {"d_ma_at_drive_time", number_or_null(plan_ma)},
                           {"d_ms_improvement_pct", number_or_null(100.0 * (1.0 - plan_ms / d_ms))},
                           {"d_ma_improvement_pct", number_or_null(100.0 * (1.0 - plan_ma / d_ma))}};
  }
  // The drive as a cross.
  auto cross = [&](double y, double span_y) {
    Series s{"this drive", {travel_time - 0.8, travel_time + 0.8, travel_time, travel_time, travel_time},
             {y, y, y, y - span_y, y + span_y}, {0.85, 0.1, 0.1, 1}, 2.2, false};
    return s;
  };
  panels[0].series.push_back(cross(d_ms, 0.04 * d_ms));
  panels[1].series.push_back(cross(d_ma, 0.04 * d_ma));
  output::prepare_directory(out);
  render::write_page(panels, "a drive against the planners' comfort/time trade-off", out / "figure_compare.png");
  return out_json;
}

}  // namespace calmride::sweep
