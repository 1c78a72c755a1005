#include "report.hpp"

#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/output/files.hpp"
#include "calmride/output/run_directory.hpp"
#include "calmride/render/figures.hpp"
#include "calmride/render/plot.hpp"
#include "calmride/vehicle/vehicle_params.hpp"
#include "run_service.hpp"
#include "sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <tuple>

namespace calmride::app::sweep {
namespace fs = std::filesystem;
using render::Colour;
using render::Panel;
using render::Series;

namespace {

// One run's result row, as the report reads it.
struct Point {
  double t = 0, d_ms = 0, d_ma = 0, peak_ax = 0, peak_ay = 0, peak_a = 0, step_median = 0, step_p99 = 0, ts = 0;
  double msi = 0;  // % after 30 laps of the planned motion (NaN for sweeps from before it existed)
  double weight = std::nan(""), tp = 0.0, mu_g = std::nan("");  // W; Tp (s); the run's vehicle's mu g (m/s^2)
  // Receding horizon: T and D of the plan put onto the route's stations (NaN for sweeps from before them).
  double t_on = std::nan(""), d_ms_on = std::nan(""), d_ma_on = std::nan("");
  std::string scenario, id;
  const nlohmann::json* row = nullptr;  // the whole result
};

Colour colour_for(std::size_t i) {
  static const Colour colours[] = {
      {0.12, 0.35, 0.80, 1}, {0.93, 0.45, 0.05, 1}, {0.20, 0.60, 0.25, 1}, {0.55, 0.25, 0.65, 1}, {0.80, 0.15, 0.15, 1},
      {0.10, 0.60, 0.65, 1}, {0.55, 0.45, 0.10, 1}, {0.45, 0.45, 0.45, 1}, {0.85, 0.40, 0.65, 1}, {0.0, 0.0, 0.0, 1}};
  return colours[i % 10];
}

// One colour per objective in every figure: MS blue, MA orange (as `plot` draws them).
Colour objective_colour(const std::string& objective) {
  return objective == "ma" ? render::palette::achieved : render::palette::planned;
}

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
  std::snprintf(b, sizeof b, "%+.2f%%", v);
  return b;
}
// A peak acceleration, bold and marked when it exceeds the car's mu g (no tyre can give it).
std::string peak(double v, double mu_g) { return v > mu_g ? "**" + f2(v) + "** (> μg)" : f2(v); }
std::string g3(double v) {
  if (std::isnan(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

// Receding-horizon configurations by Tp (colour) and Ts (line style).
Colour tp_colour(double tp, const std::set<double>& all) {
  return colour_for(2 + static_cast<std::size_t>(std::distance(
                            all.begin(), all.find(tp))));  // green, purple, red, ...: not the objectives' colours
}
void style_by_ts(Series& s, double ts, const std::set<double>& all) {
  const auto i = std::distance(all.begin(), all.find(ts)) % 3;
  s.dashed = i == 1, s.dotted = i == 2;
}
std::string config_label(double tp, double ts) {
  char b[64];
  std::snprintf(b, sizeof b, "Tp %g, Ts %g", tp, ts);
  return b;
}

// The integral planner's optimum at exactly a receding-horizon run's travel
// time T, for its loss: solved for T with a 5 ms time tolerance, then moved
// onto T by the envelope theorem (at the optimum of D + W T, dD/dT = -W).
// In the run's formulation (its "planner" options). Cached per scenario,
// objective, T (to 1 ms) and options in the sweep directory's
// integral_reference.json, so a second report solves nothing.
class IntegralReference {
 public:
  explicit IntegralReference(fs::path file) : file_(std::move(file)) {
    if (fs::exists(file_)) cache_ = read_json_file(file_.string());
    if (!cache_.is_object()) cache_ = nlohmann::json::object();
  }
  // D_MS and D_MA of the integral plan of `objective` at travel time t; the search starts at W = start_weight.
  std::pair<double, double> at(const std::string& scenario, const std::string& objective, double t, double start_weight,
                               const nlohmann::json& options) {
    char text[256];
    std::snprintf(text, sizeof text, "%s|%s|%.3f", scenario.c_str(), objective.c_str(), t);
    const std::string key = options.empty() ? std::string(text) : text + ("|" + json_text(options));
    if (!cache_.contains(key)) {
      app::PlanSpec spec;
      spec.scenario = scenarios::parse_scenario_ref(scenario);
      spec.objective = planner::parse_objective(objective, file_.string());
      spec.request.target_time = t;
      if (start_weight > 0.0) spec.search_start_weight = start_weight;
      spec.options = options;
      spec.options["target_time_tolerance"] = 0.005;
      spec.source = "integral reference for " + key;
      const planner::Plan plan = app::plan(spec);
      app::require_converged(plan);
      const double shift = -plan.weight * (t - plan.travel_time());  // dD/dT = -W, onto t exactly
      const bool ms = spec.objective == planner::Objective::ms;
      cache_[key] = {{"d_ms", plan.metrics.d_ms + (ms ? shift : 0.0)},
                     {"d_ma", plan.metrics.d_ma + (ms ? 0.0 : shift)},
                     {"solved_travel_time_s", plan.travel_time()},
                     {"weight", plan.weight}};
      dirty_ = true;
    }
    return {cache_[key]["d_ms"].get<double>(), cache_[key]["d_ma"].get<double>()};
  }
  void save() const {
    if (!dirty_) return;
    try {
      output::write_json_atomic(file_, cache_);
    } catch (const std::exception&) {  // a read-only sweep directory: the cache only saves time
    }
  }

 private:
  fs::path file_;
  nlohmann::json cache_;
  bool dirty_ = false;
};

// Drives (the RH planner in the loop): each run's comfort planned vs achieved and its re-plans.
std::string drive_section(const std::vector<Point>& drives) {
  if (drives.empty()) return "";
  std::string md =
      "## Drives: the planner in the loop\n\nD of the objective (D_MS for MS, D_MA for MA): executed plan, and "
      "achieved by the car. "
      "With estimation noise the executed plan carries the noise (docs/TRACKING.md); read the achieved columns.\n\n"
      "| objective | Tp | Ts | W | solver | disturbances | seed | T (s) | D planned | D achieved | re-plans | deadline "
      "misses | "
      "fallbacks | latency p99 (ms) | max plan jump (m) | skid (s) | verdict |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto number = [](const nlohmann::json& r, const char* key, int digits) {
    return r.contains(key) && r[key].is_number() ? core::fixed(r[key].get<double>(), digits) : std::string("");
  };
  for (const Point& p : drives) {
    const nlohmann::json& r = *p.row;
    const bool ms = r.value("objective", "ms") == "ms";
    md += "| " + r.value("objective", "") + " | " + number(r, "tp", 1) + " | " + number(r, "ts", 1) + " | " +
          number(r, "weight_found", 3) + " | " + r.value("solver_name", "") + " | " + r.value("disturbances", "") +
          " | " + number(r, "seed", 0) + " | " + core::fixed(p.t, 2) + " | " + core::fixed(ms ? p.d_ms : p.d_ma, 1) +
          " | " + number(r, ms ? "achieved_d_ms" : "achieved_d_ma", 1) + " | " + number(r, "replans", 0) + " | " +
          number(r, "deadline_misses", 0) + " | " + number(r, "drive_fallbacks", 0) + " | " +
          number(r, "latency_p99_ms", 2) + " | " + number(r, "plan_jump_max_m", 3) + " | " +
          number(r, "skid_time_s", 2) + " | " + r.value("verdict", "") + " |\n";
  }
  return md + "\n";
}

// The integral planner's trade-off figure, its runs with W and peaks, and,
// with both objectives, their differences at equal travel time.
std::string integral_section(const std::map<std::string, std::vector<Point>>& integral, const fs::path& out,
                             ReportFiles& files) {
  std::string md;
  if (integral.empty()) return md;
  std::vector<Panel> panels = {{"D_MS vs travel time (integral)", "travel time T (s)", "D_MS (m²/s³)", {}, true},
                               {"D_MA vs travel time (integral)", "travel time T (s)", "D_MA (m²/s³)", {}, true}};
  for (const auto& [objective, curve] : integral) {
    Series ms{objective + " plan", {}, {}, objective_colour(objective), 1.6, false}, ma = ms;
    ms.markers = ma.markers = true;
    for (const Point& p : curve)
      ms.x.push_back(p.t), ms.y.push_back(p.d_ms), ma.x.push_back(p.t), ma.y.push_back(p.d_ma);
    panels[0].series.push_back(ms);
    panels[1].series.push_back(ma);
  }
  const fs::path f = out / "figure_integral_tradeoff.png";
  render::write_page(panels, "integral planner: comfort vs travel time", f);
  files.files.push_back(f);
  md +=
      "## Integral: MS vs MA\n\n![trade-off](figure_integral_tradeoff.png)\n\n"
      "The runs (peak accelerations above the car's μg in bold: no tyre gives them):\n\n"
      "| objective | W | T (s) | D_MS | D_MA | MSI, 30 laps (%) | peak ax | peak ay | peak a "
      "|\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [objective, curve] : integral)
    for (const Point& p : curve)
      md += "| " + objective + " | " + g3(p.weight) + " | " + f2(p.t) + " | " + f2(p.d_ms) + " | " + f2(p.d_ma) +
            " | " + f2(p.msi) + " | " + peak(p.peak_ax, p.mu_g) + " | " + peak(p.peak_ay, p.mu_g) + " | " +
            peak(p.peak_a, p.mu_g) + " |\n";
  md += "\n";
  if (integral.count("ms") && integral.count("ma")) {
    md +=
        "At equal travel time (log-linear interpolation between the runs; MSI: predicted sickness incidence, IN1, "
        "after 30 laps "
        "of the planned motion):\n\n| T (s) | D_MS of MS | D_MS of MA | MS lower by | D_MA of MS | D_MA of MA | MA "
        "lower by | "
        "MSI of MS (%) | MSI of MA (%) | MS lower by |\n|---|---|---|---|---|---|---|---|---|---|\n";
    const auto &ms = integral.at("ms"), &ma = integral.at("ma");
    const double lo = std::max(ms.front().t, ma.front().t), hi = std::min(ms.back().t, ma.back().t);
    for (double t = std::ceil(lo / 5.0) * 5.0; t <= hi; t += 5.0) {
      const double a = at_time(ms, t, &Point::d_ms), b = at_time(ma, t, &Point::d_ms);
      const double c2 = at_time(ms, t, &Point::d_ma), d = at_time(ma, t, &Point::d_ma);
      const double e = at_time(ms, t, &Point::msi), g = at_time(ma, t, &Point::msi);
      md += "| " + f2(t) + " | " + f2(a) + " | " + f2(b) + " | " + pct(100.0 * (1.0 - a / b)) + " | " + f2(c2) + " | " +
            f2(d) + " | " + pct(100.0 * (1.0 - d / c2)) + " | " + f2(e) + " | " + f2(g) + " | " +
            pct(100.0 * (1.0 - e / g)) + " |\n";
    }
    md += "\n";
  }
  return md;
}

// The integral planner's peak accelerations against W, with mu g (the paper's
// peak-acceleration figure; the receding-horizon runs' peaks are in their tables).
std::string peaks_section(const std::map<std::string, std::vector<Point>>& integral, const fs::path& out,
                          ReportFiles& files) {
  std::vector<Panel> panels = {{"peak |a_x| vs W", "weight W", "peak |a_x| (m/s²)", {}, true},
                               {"peak |a_y| vs W", "weight W", "peak |a_y| (m/s²)", {}, true},
                               {"peak |a| vs W", "weight W", "peak |a| (m/s²)", {}, true}};
  double w_lo = INFINITY, w_hi = -INFINITY, mu_g = std::nan("");
  for (const auto& [objective, curve] : integral) {
    std::vector<Point> by_w = curve;
    std::sort(by_w.begin(), by_w.end(), [](const Point& a, const Point& b) { return a.weight < b.weight; });
    Series s{objective + " integral", {}, {}, objective_colour(objective), 1.4, false};
    s.markers = true;
    Series sx = s, sy = s;
    for (const Point& p : by_w) {
      if (!std::isfinite(p.weight)) continue;
      sx.x.push_back(p.weight), sx.y.push_back(p.peak_ax), sy.x.push_back(p.weight), sy.y.push_back(p.peak_ay);
      s.x.push_back(p.weight), s.y.push_back(p.peak_a);
      w_lo = std::min(w_lo, p.weight), w_hi = std::max(w_hi, p.weight), mu_g = p.mu_g;
    }
    panels[0].series.push_back(sx), panels[1].series.push_back(sy), panels[2].series.push_back(s);
  }
  if (!std::isfinite(w_lo) || !std::isfinite(mu_g)) return "";
  for (Panel& p : panels) p.series.push_back({"μg", {w_lo, w_hi}, {mu_g, mu_g}, {0.45, 0.45, 0.45, 1}, 1.0, true});
  const fs::path f = out / "figure_peaks.png";
  render::write_page(panels, "peak accelerations vs W (grey dashed: the car's μg)", f);
  files.files.push_back(f);
  return "## Integral: peak accelerations vs W\n\n![peaks](figure_peaks.png)\n\n";
}

// One objective's receding-horizon configurations against the integral planner
// of the same objective, its loss solved exactly at each run's travel time:
// figure (trade-off, loss per configuration, step time p99) and table.
// The receding-horizon section's heading, explanation and table header.
std::string receding_intro(const std::string& objective, const std::string& d_name) {
  return "## Receding horizon, objective " + objective + "\n\n![" + objective + "](figure_receding_" + objective +
         ".png)\n\nLoss: D against the integral planner's optimum solved at the same travel time (not "
         "interpolated), both on the route's stations: the receding-horizon plan, whose rows are one step Ts apart, is "
         "put "
         "onto them (offset: a cubic spline in s through its rows; speed: v² linear in s), since D depends on the "
         "segments it is evaluated on. "
         "T and D are the plan's own. Peak accelerations above the car's μg in bold.\n\n| Tp (s) | Ts (s) | W | T (s) "
         "| " +
         d_name + " | " + d_name + " on the stations | integral " + d_name +
         " at that T | loss | MSI, 30 laps (%) | "
         "peak ax | peak ay | peak a | step median (ms) | step p99 (ms) | Ts / p99 |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
}

// One plan's table row; `loss` (%) against the integral optimum at the same travel time.
std::string loss_row(const Point& p, double tp, double ts, const std::string& objective, IntegralReference& reference,
                     double& loss) {
  // Compared on the integral problem's stations where the sweep recorded it, else on the plan's own segments.
  const bool on_stations = std::isfinite(p.t_on);
  const double t = on_stations ? p.t_on : p.t,
               d = on_stations ? (objective == "ms" ? p.d_ms_on : p.d_ma_on) : metric(p, objective);
  const auto [ref_ms, ref_ma] =
      reference.at(p.scenario, objective, t, p.weight, p.row->value("planner", nlohmann::json::object()));
  const double ref = objective == "ms" ? ref_ms : ref_ma;
  loss = 100.0 * (d / ref - 1.0);
  return "| " + f2(tp) + " | " + f2(ts) + " | " + g3(p.weight) + " | " + f2(p.t) + " | " + f2(metric(p, objective)) +
         " | " + (on_stations ? f2(d) : "n/a") + " | " + f2(ref) + " | " + pct(loss) + " | " + f2(p.msi) + " | " +
         peak(p.peak_ax, p.mu_g) + " | " + peak(p.peak_ay, p.mu_g) + " | " + peak(p.peak_a, p.mu_g) + " | " +
         f2(p.step_median) + " | " + f2(p.step_p99) + " | " + f2(ts * 1000.0 / p.step_p99) + " |\n";
}

std::string receding_section(const std::string& objective,
                             const std::map<std::pair<double, double>, std::vector<Point>>& configs,
                             const std::map<std::string, std::vector<Point>>& integral, IntegralReference& reference,
                             const fs::path& out, ReportFiles& files) {
  const std::string d_name = objective == "ms" ? "D_MS" : "D_MA";
  std::vector<Panel> panels = {
      {d_name + " vs travel time (each plan on its own segments)", "travel time T (s)", d_name + " (m²/s³)", {}, true},
      {"mean loss vs the integral optimum at equal T", "Ts (s)", "loss (%)", {}, true},
      {"step time p99 vs Ts (log)", "Ts (s)", "p99 (ms)", {}, true}};
  panels[2].log_y = true;
  std::set<double> tps, tss;
  for (const auto& [key, curve] : configs) tps.insert(key.first), tss.insert(key.second);
  if (integral.count(objective)) {
    Series s{"integral", {}, {}, objective_colour(objective), 2.2, false};
    s.markers = true;
    for (const Point& p : integral.at(objective)) s.x.push_back(p.t), s.y.push_back(metric(p, objective));
    panels[0].series.push_back(s);
  }
  std::map<double, Series> loss_by_tp, p99_by_tp;
  int below_optimum = 0;
  std::string md = receding_intro(objective, d_name);
  for (const auto& [key, curve] : configs) {
    const auto [tp, ts] = key;
    Series s{config_label(tp, ts), {}, {}, tp_colour(tp, tps), 1.3, false};
    style_by_ts(s, ts, tss);
    s.markers = true;
    double loss_sum = 0.0, worst_p99 = 0.0;
    for (const Point& p : curve) {
      double loss = 0.0;
      md += loss_row(p, tp, ts, objective, reference, loss);
      loss_sum += loss, worst_p99 = std::max(worst_p99, p.step_p99);
      below_optimum += loss < -0.1;
      s.x.push_back(p.t), s.y.push_back(metric(p, objective));
    }
    panels[0].series.push_back(s);
    auto by_tp = [&](std::map<double, Series>& m) -> Series& {
      Series base{"Tp " + g3(tp) + " s", {}, {}, tp_colour(tp, tps), 1.6, false};
      base.markers = true;
      return m.try_emplace(tp, base).first->second;
    };
    Series& l = by_tp(loss_by_tp);
    l.x.push_back(ts), l.y.push_back(loss_sum / static_cast<double>(curve.size()));
    Series& q = by_tp(p99_by_tp);
    q.x.push_back(ts), q.y.push_back(worst_p99);
  }
  if (below_optimum > 0)
    md +=
        "\n**" + std::to_string(below_optimum) +
        " run(s) above lie below the integral optimum by more than 0.1%.** "
        "On the stations no plan can (the integral optimum is the least D at its T there); runs from sweeps that did "
        "not "
        "record D on the stations are compared on their own segments, where a step Ts long gives a different D for the "
        "same motion. Do not read such a run as a better plan.\n";
  for (auto& [tp, s] : loss_by_tp) panels[1].series.push_back(s);
  panels[1].series.push_back({"no loss", {*tss.begin(), *tss.rbegin()}, {0.0, 0.0}, {0.45, 0.45, 0.45, 1}, 1.0, true});
  for (auto& [tp, s] : p99_by_tp) panels[2].series.push_back(s);
  Series threshold{"real time: Ts", {}, {}, {0.8, 0.1, 0.1, 1}, 1.2, true};
  for (double ts : tss) threshold.x.push_back(ts), threshold.y.push_back(1000.0 * ts);
  panels[2].series.push_back(threshold);
  const fs::path f = out / ("figure_receding_" + objective + ".png");
  render::write_page(panels,
                     "receding horizon, objective " + objective + " (colour: Tp; line: Ts solid < dashed < dotted)", f);
  files.files.push_back(f);
  return md + "\n";
}

// Motion profiles (speed, a_x, a_y against distance) of the runs whose plans
// the sweep kept (--keep-plans), at the travel time most runs share.
std::string profiles_section(const std::string& objective, const std::vector<Point>& runs, const fs::path& dir,
                             const fs::path& out, ReportFiles& files) {
  std::vector<const Point*> kept;
  for (const Point& p : runs)
    if (p.row->contains("plan_dir")) kept.push_back(&p);
  if (kept.empty()) return "";
  std::stable_sort(kept.begin(), kept.end(),
                   [](const Point* a, const Point* b) { return std::tie(a->tp, a->ts) < std::tie(b->tp, b->ts); });
  std::map<double, int> targets;  // the target (or the rounded travel time) most runs share
  for (const Point* p : kept) ++targets[std::round(p->row->value("target_time", p->t))];
  const double target =
      std::max_element(targets.begin(), targets.end(), [](auto& a, auto& b) { return a.second < b.second; })->first;
  std::vector<Panel> panels = {{"speed", "distance s (m)", "v (m/s)", {}, true},
                               {"longitudinal acceleration", "distance s (m)", "a_x (m/s²)", {}, true},
                               {"lateral acceleration", "distance s (m)", "a_y (m/s²)", {}, true}};
  std::set<double> tps, tss;
  for (const Point* p : kept)
    if (p->tp > 0.0) tps.insert(p->tp), tss.insert(p->ts);
  for (const Point* p : kept) {
    if (std::round(p->row->value("target_time", p->t)) != target) continue;
    const planner::Plan plan = output::RunDirectory(dir / p->row->at("plan_dir").get<std::string>()).read_plan();
    Series s{p->tp > 0.0 ? config_label(p->tp, p->ts) : "integral", {}, {}, objective_colour(objective), 2.0, false};
    if (p->tp > 0.0) s.colour = tp_colour(p->tp, tps), s.width = 1.2, style_by_ts(s, p->ts, tss);
    Series ax = s, ay = s;
    for (const planner::PlanRow& r : plan.rows)
      s.x.push_back(r.s), s.y.push_back(r.v), ax.x.push_back(r.s), ax.y.push_back(r.ax), ay.x.push_back(r.s),
          ay.y.push_back(r.ay);
    panels[0].series.push_back(s), panels[1].series.push_back(ax), panels[2].series.push_back(ay);
  }
  const std::string name = "figure_profiles_" + objective + ".png";
  render::write_page(panels, "motion profiles, objective " + objective + ", T ≈ " + f2(target) + " s", out / name);
  files.files.push_back(out / name);
  return "## Motion profiles, objective " + objective + " (T ≈ " + f2(target) + " s)\n\n![profiles](" + name + ")\n\n";
}

// A verdict reason without its numbers ("the footprint left the lane for 0.5 s
// (first at ...)" -> "the footprint left the lane for ..."), to count reasons by kind.
std::string reason_kind(const std::string& reason) {
  const std::size_t digit = reason.find_first_of("0123456789");
  if (digit == std::string::npos) return reason;
  std::string kind = reason.substr(0, digit);
  while (!kind.empty() && (kind.back() == ' ' || kind.back() == '-' || kind.back() == '(')) kind.pop_back();
  return kind + " ...";
}

// Tracked runs: verdicts and reasons per controller x model, achieved against
// planned comfort, tracking errors and friction use.
std::string closed_loop_section(const std::vector<Point>& all, const fs::path& out, ReportFiles& files) {
  std::map<std::pair<std::string, std::string>, std::vector<const Point*>> groups;
  for (const Point& p : all)
    if (p.row->contains("verdict"))
      groups[{p.row->at("controller").get<std::string>(), p.row->at("model").get<std::string>()}].push_back(&p);
  if (groups.empty()) return "";
  std::string md =
      "## Closed loop: can a car drive the plans?\n\n![closed loop](figure_closed_loop.png)\n\n"
      "| controller | model | runs | feasible | infeasible | achieved / planned D_MS (median) | achieved / planned "
      "D_MA "
      "(median) | RMS lateral error (m, mean) | max lateral error (m) | max friction use "
      "|\n|---|---|---|---|---|---|---|---|---|---|\n";
  std::vector<Panel> panels = {
      {"achieved vs planned D_MS (grey: equal)", "planned D_MS (m²/s³)", "achieved D_MS (m²/s³)", {}, true},
      {"friction use vs planned peak |a| / μg (grey: the limit)",
       "planned peak |a| / μg",
       "max friction use",
       {},
       true}};
  std::map<std::pair<std::string, std::string>, int> reasons;  // (kind of reason, controller + model) -> runs
  double lo = INFINITY, hi = -INFINITY, r_hi = 0.0;
  std::size_t c = 0;
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? std::nan("") : v[v.size() / 2];
  };
  for (const auto& [key, runs] : groups) {
    int feasible = 0;
    double rms = 0.0, max_err = 0.0, friction = 0.0;
    std::vector<double> ms_ratio, ma_ratio;
    Series d{key.first + ", " + key.second, {}, {}, colour_for(2 + c), 0.0, false};
    d.markers = true;
    Series u = d;
    for (const Point* p : runs) {
      const nlohmann::json& r = *p->row;
      feasible += r["verdict"] == "feasible";
      if (r["verdict"] != "feasible") ++reasons[{reason_kind(r.value("reason", "")), key.first + ", " + key.second}];
      rms += r["rms_lat_error"].get<double>(), max_err = std::max(max_err, r["max_lat_error"].get<double>());
      friction = std::max(friction, r["max_friction_use"].get<double>());
      ms_ratio.push_back(r["achieved_d_ms"].get<double>() / p->d_ms),
          ma_ratio.push_back(r["achieved_d_ma"].get<double>() / p->d_ma);
      d.x.push_back(p->d_ms), d.y.push_back(r["achieved_d_ms"].get<double>());
      u.x.push_back(p->peak_a / p->mu_g), u.y.push_back(r["max_friction_use"].get<double>());
      lo = std::min({lo, p->d_ms, d.y.back()}), hi = std::max({hi, p->d_ms, d.y.back()}),
      r_hi = std::max(r_hi, u.x.back());
    }
    const int n = static_cast<int>(runs.size());
    md += "| " + key.first + " | " + key.second + " | " + std::to_string(n) + " | " + std::to_string(feasible) + " | " +
          std::to_string(n - feasible) + " | " + f2(median(ms_ratio)) + " | " + f2(median(ma_ratio)) + " | " +
          g3(rms / n) + " | " + g3(max_err) + " | " + f2(friction) + " |\n";
    panels[0].series.push_back(d), panels[1].series.push_back(u);
    ++c;
  }
  panels[0].series.push_back({"equal", {lo, hi}, {lo, hi}, {0.45, 0.45, 0.45, 1}, 1.0, true});
  panels[1].series.push_back({"limit 1", {0.0, std::max(1.0, r_hi)}, {1.0, 1.0}, {0.45, 0.45, 0.45, 1}, 1.0, true});
  if (!reasons.empty()) {
    md +=
        "\nWhy runs were judged infeasible (the first reason of each, its numbers left out):\n\n| reason | controller, "
        "model | runs |\n|---|---|---|\n";
    for (const auto& [reason, n] : reasons)
      md += "| " + reason.first + " | " + reason.second + " | " + std::to_string(n) + " |\n";
  }
  render::write_page(panels, "closed loop: achieved vs planned", out / "figure_closed_loop.png");
  files.files.push_back(out / "figure_closed_loop.png");
  return md + "\n";
}

Point point_of(const nlohmann::json& r) {
  Point p;
  p.t = r["travel_time_s"].get<double>(), p.d_ms = r["d_ms"].get<double>(), p.d_ma = r["d_ma"].get<double>();
  p.peak_ax = r["peak_ax"].get<double>(), p.peak_ay = r["peak_ay"].get<double>(), p.peak_a = r["peak_a"].get<double>();
  p.step_median = r.value("step_ms_median", 0.0), p.step_p99 = r.value("step_ms_p99", 0.0), p.ts = r.value("ts", 0.0);
  p.msi = r.value("msi_30_laps", std::nan(""));
  p.weight = r.value("weight_found", std::nan(""));
  p.t_on = r.value("travel_time_on_stations_s", std::nan(""));
  p.d_ms_on = r.value("d_ms_on_stations", std::nan("")), p.d_ma_on = r.value("d_ma_on_stations", std::nan(""));
  p.tp = r.value("tp", 0.0);
  p.scenario = r.value("scenario", std::string());
  p.id = r.value("id", std::string());
  const nlohmann::json overrides = r.value("vehicle_overrides", nlohmann::json::object());
  p.mu_g = vehicle::vehicle_params_from_json(overrides, "result " + p.id).max_lateral_acceleration();
  p.row = &r;
  return p;
}

}  // namespace

ReportFiles write_report(const fs::path& dir, const fs::path& out) {
  const std::vector<nlohmann::json> results = read_results(dir);
  if (results.empty()) throw InputError(dir.string(), "runs", "", "no results here (is it a sweep directory?)");
  output::prepare_directory(out);
  ReportFiles files;
  std::vector<Point> all;
  for (const nlohmann::json& r : results)
    if (r.value("status", "") != "failed" && r.contains("travel_time_s")) all.push_back(point_of(r));
  files.runs = static_cast<int>(all.size());
  std::map<std::string, std::vector<Point>> integral, by_objective;                   // objective -> runs
  std::map<std::string, std::map<std::pair<double, double>, std::vector<Point>>> rh;  // objective -> (tp, ts) -> runs
  std::set<std::string> plans;  // tracked sweeps repeat each plan once per controller x model: plan tables take it once
  std::vector<Point> drives;    // mode drive: the planner in the loop
  for (const Point& p : all) {
    const nlohmann::json& r = *p.row;
    nlohmann::json plan_inputs = nlohmann::json::object();  // the run's inputs without controller and model
    for (const char* k : {"scenario", "objective", "mode", "tp", "ts", "weight", "target_time", "vehicle",
                          "vehicle_overrides", "disturbances", "seed", "solver"})
      if (r.contains(k)) plan_inputs[k] = r[k];
    const std::string plan_key = json_text(plan_inputs);
    if (!plans.insert(plan_key).second) continue;
    const std::string objective = r.at("objective").get<std::string>();
    by_objective[objective].push_back(p);
    const std::string mode = p.row->at("mode").get<std::string>();
    if (mode == "rh")
      rh[objective][{p.tp, p.ts}].push_back(p);
    else if (mode == "drive")
      drives.push_back(p);
    else
      integral[objective].push_back(p);
  }
  auto by_time = [](std::vector<Point>& v) {
    std::sort(v.begin(), v.end(), [](const Point& a, const Point& b) { return a.t < b.t; });
  };
  for (auto& [o, v] : integral) by_time(v);
  for (auto& [o, m] : rh)
    for (auto& [k, v] : m) by_time(v);

  std::string md =
      "# Study report\n\nFrom `" + dir.string() + "` (" + std::to_string(files.runs) + " runs with results).\n\n";
  md += integral_section(integral, out, files);
  md += peaks_section(integral, out, files);
  IntegralReference reference(dir / "integral_reference.json");
  for (const auto& [objective, configs] : rh)
    md += receding_section(objective, configs, integral, reference, out, files);
  reference.save();
  for (const auto& [objective, runs] : by_objective) md += profiles_section(objective, runs, dir, out, files);
  md += drive_section(drives);
  md += closed_loop_section(all, out, files);
  output::write_file_atomic(out / "report.md", md);
  files.files.push_back(out / "report.md");
  return files;
}

nlohmann::json compare_drive(const fs::path& dir, double travel_time, double d_ms, double d_ma, const fs::path& figure,
                             output::FileSet& files) {
  std::map<std::string, std::vector<Point>> integral;
  const std::vector<nlohmann::json> results = read_results(dir);
  for (const nlohmann::json& r : results)
    if (r.value("status", "") != "failed" && r.contains("travel_time_s") && r["mode"] == "integral")
      integral[r["objective"].get<std::string>()].push_back(point_of(r));
  if (integral.empty()) throw InputError(dir.string(), "runs", "", "no integral planner results to compare with");
  std::vector<Panel> panels = {{"D_MS vs travel time", "travel time T (s)", "D_MS (m²/s³)", {}, true},
                               {"D_MA vs travel time", "travel time T (s)", "D_MA (m²/s³)", {}, true}};
  nlohmann::json out_json = nlohmann::json::object();
  for (auto& [objective, curve] : integral) {
    std::sort(curve.begin(), curve.end(), [](const Point& a, const Point& b) { return a.t < b.t; });
    Series ms{objective + " planner (integral)", {}, {}, objective_colour(objective), 1.6, false}, ma = ms;
    for (const Point& p : curve)
      ms.x.push_back(p.t), ms.y.push_back(p.d_ms), ma.x.push_back(p.t), ma.y.push_back(p.d_ma);
    panels[0].series.push_back(ms);
    panels[1].series.push_back(ma);
    const double plan_ms = at_time(curve, travel_time, &Point::d_ms),
                 plan_ma = at_time(curve, travel_time, &Point::d_ma);
    auto number_or_null = [](double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); };
    out_json[objective] = {{"d_ms_at_drive_time", number_or_null(plan_ms)},
                           {"d_ma_at_drive_time", number_or_null(plan_ma)},
                           {"d_ms_improvement_pct", number_or_null(100.0 * (1.0 - plan_ms / d_ms))},
                           {"d_ma_improvement_pct", number_or_null(100.0 * (1.0 - plan_ma / d_ma))}};
  }
  // The drive as a cross.
  auto cross = [&](double y, double span_y) {
    Series s{"this drive",
             {travel_time - 0.8, travel_time + 0.8, travel_time, travel_time, travel_time},
             {y, y, y, y - span_y, y + span_y},
             {0.85, 0.1, 0.1, 1},
             2.2,
             false};
    return s;
  };
  panels[0].series.push_back(cross(d_ms, 0.04 * d_ms));
  panels[1].series.push_back(cross(d_ma, 0.04 * d_ma));
  files.add(figure, render::page_bytes(panels, "a drive against the planners' comfort/time trade-off", figure));
  return out_json;
}

}  // namespace calmride::app::sweep
