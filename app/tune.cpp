#include "tune.hpp"

#include "run_service.hpp"

#include "calmride/core/csv.hpp"
#include "calmride/output/files.hpp"
#include "calmride/render/figures.hpp"
#include "calmride/render/plot.hpp"
#include "calmride/render/video.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/tracking/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace calmride::app::sweep {
namespace {

double* gain_field(tracking::Gains& g, const std::string& name) { return core::find_number(g, name); }

tracking::Gains with(const std::vector<TuneParam>& space, const std::vector<double>& values) {
  tracking::Gains g;
  for (std::size_t i = 0; i < space.size(); ++i) *gain_field(g, space[i].name) = values[i];
  return g;
}

std::vector<vehicle::VehicleParams> variations(bool robust) {
  const vehicle::VehicleParams nominal;
  if (!robust) return {nominal};
  std::vector<vehicle::VehicleParams> out;
  for (double mass : {0.85, 1.15})
    for (double mu : {0.6, 1.0})
      for (double cog : {0.9, 1.1}) {
        vehicle::VehicleParams p = nominal;
        p.mass *= mass, p.yaw_inertia *= mass, p.friction = mu, p.cog_height *= cog;
        out.push_back(p);
      }
  return out;
}

}  // namespace

std::vector<TuneParam> default_space(tracking::Controller c) {
  switch (c) {
    case tracking::Controller::stanley:
      return {{"stanley.gain", 0.5, 6.0, 8}, {"stanley.softening", 0.2, 3.0, 5}};
    case tracking::Controller::pure_pursuit:
      return {{"pure_pursuit.lookahead_time", 0.2, 1.5, 8}, {"pure_pursuit.min_lookahead", 1.0, 8.0, 5}};
    case tracking::Controller::lqr:
      return {{"lqr.q_lateral", 0.2, 4.0, 8}, {"lqr.r_steer", 1.0, 20.0, 5}};
    case tracking::Controller::mpc:
      return {{"mpc.q_lateral", 0.2, 4.0, 8}, {"mpc.r_steer", 1.0, 20.0, 5}};
  }
  return {};
}

std::vector<TuneParam> read_space(const std::string& path) {
  const nlohmann::json doc = read_json_file(path);
  const JsonFields f(doc, path, "");
  const nlohmann::json& list = f.array("params");
  std::vector<TuneParam> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const JsonFields p = f.element(list, i, "params");
    TuneParam t{p.string("name"), p.number("min"), p.number("max"), p.integer("steps", 5)};
    tracking::Gains probe;
    if (!gain_field(probe, t.name))
      p.fail("name", "\"" + t.name + "\"", "not a tunable gain (e.g. stanley.gain, lqr.r_steer)");
    if (!(t.min > 0.0) || !(t.max > t.min)) p.fail("max", number_text(t.max), "needs 0 < min < max");
    if (t.steps < 2) p.fail("steps", std::to_string(t.steps), "must be at least 2");
    for (const double bound : {t.min, t.max}) {  // the gains the search would try, named by this file
      tracking::Gains at = probe;
      *gain_field(at, t.name) = bound;
      tracking::validate(at, path + " params[" + std::to_string(i) + "]");
    }
    p.reject_unknown_keys();
    out.push_back(t);
  }
  f.reject_unknown_keys();
  return out;
}

namespace {

using Search = std::function<double(const std::vector<double>&)>;  // penalised objective at gains

// Infeasible points rank behind every feasible one.
double score(const TuneEvaluation& e) { return e.metric + (e.feasible ? 0.0 : 1e3); }

double metric_of(const tracking::FeasibilityReport& r, TuneMetric metric) {
  switch (metric) {
    case TuneMetric::rms_lat_error:
      return r.rms_lateral_error;
    case TuneMetric::max_lat_error:
      return r.max_lateral_error;
    case TuneMetric::rms_speed_error:
      return r.rms_speed_error;
    case TuneMetric::d_ms_gap:
      break;
  }
  return std::abs(r.d_ms.achieved / r.d_ms.planned - 1.0);
}

// Every point of the grid, the first parameter varying fastest.
void search_grid(const std::vector<TuneParam>& space, const Search& evaluate) {
  std::vector<int> index(space.size(), 0);
  for (bool more = true; more;) {
    std::vector<double> v;
    for (std::size_t i = 0; i < space.size(); ++i)
      v.push_back(space[i].min + (space[i].max - space[i].min) * index[i] / (space[i].steps - 1));
    evaluate(v);
    more = false;
    for (std::size_t i = 0; i < space.size() && !more; ++i) {
      if (++index[i] < space[i].steps)
        more = true;
      else
        index[i] = 0;
    }
  }
}

// Nelder-Mead in the box, normalised to [0, 1] per parameter, from `start`
// (already evaluated: `start_score`) until `evaluations()` reaches `budget`.
void search_nelder_mead(const std::vector<TuneParam>& space, const std::vector<double>& start, double start_score,
                        int budget, const std::function<int()>& evaluations, const Search& evaluate) {
  const std::size_t n = space.size();
  auto at = [&](const std::vector<double>& u) {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i)
      v[i] = space[i].min + std::clamp(u[i], 0.0, 1.0) * (space[i].max - space[i].min);
    return evaluate(v);
  };
  std::vector<std::vector<double>> simplex;
  std::vector<double> u0(n);
  for (std::size_t i = 0; i < n; ++i)
    u0[i] = std::clamp((start[i] - space[i].min) / (space[i].max - space[i].min), 0.0, 1.0);
  simplex.push_back(u0);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> u = u0;
    u[i] = u[i] < 0.75 ? u[i] + 0.25 : u[i] - 0.25;
    simplex.push_back(u);
  }
  std::vector<double> f(simplex.size());
  f[0] = start_score;
  for (std::size_t i = 1; i < simplex.size(); ++i) f[i] = at(simplex[i]);
  while (evaluations() < budget) {
    std::vector<std::size_t> order(simplex.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return f[a] < f[b]; });
    const std::size_t worst = order.back(), second = order[order.size() - 2], best = order.front();
    if (f[worst] - f[best] < 1e-7) break;  // metrics are metres or ratios; the penalty is additive
    std::vector<double> centroid(n, 0.0);
    for (std::size_t k : order)
      if (k != worst)
        for (std::size_t i = 0; i < n; ++i) centroid[i] += simplex[k][i] / static_cast<double>(n);
    auto along = [&](double t) {
      std::vector<double> u(n);
      for (std::size_t i = 0; i < n; ++i) u[i] = centroid[i] + t * (simplex[worst][i] - centroid[i]);
      return u;
    };
    const std::vector<double> ur = along(-1.0);
    const double fr = at(ur);
    if (fr < f[best]) {
      const std::vector<double> ue = along(-2.0);
      const double fe = at(ue);
      simplex[worst] = fe < fr ? ue : ur, f[worst] = std::min(fe, fr);
    } else if (fr < f[second]) {
      simplex[worst] = ur, f[worst] = fr;
    } else {
      const std::vector<double> uc = along(0.5);
      const double fc = at(uc);
      if (fc < f[worst]) {
        simplex[worst] = uc, f[worst] = fc;
      } else {  // shrink towards the best
        for (std::size_t k : order)
          if (k != best) {
            for (std::size_t i = 0; i < n; ++i)
              simplex[k][i] = simplex[best][i] + 0.5 * (simplex[k][i] - simplex[best][i]);
            f[k] = at(simplex[k]);
          }
      }
    }
  }
}

}  // namespace

TuneResult tune(const planner::Plan& plan, const scenarios::Route& route, const TuneOptions& o,
                const std::function<void(const std::string&)>& progress) {
  const std::vector<TuneParam> space = o.space.empty() ? default_space(o.controller) : o.space;
  const std::string metric = core::enum_name(tune_metric_names, o.metric);
  const std::vector<vehicle::VehicleParams> cars = variations(o.robust);
  TuneResult result;
  // The worst metric over the vehicle variations; feasible only if every car is
  // feasible without steering-rate saturation.
  const Search evaluate = [&](std::vector<double> v) {
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::clamp(v[i], space[i].min, space[i].max);
    TuneEvaluation e{v, 0.0, true};
    for (const vehicle::VehicleParams& car : cars) {
      app::TrackSpec spec;
      spec.controller = o.controller, spec.model = o.model, spec.vehicle = car, spec.gains = with(space, v);
      spec.sickness.reset();  // not a tuning metric
      const tracking::FeasibilityReport r = app::track(plan, route, spec).report;
      e.metric = std::max(e.metric, metric_of(r, o.metric));
      e.feasible = e.feasible && r.feasible && r.saturation_steer_rate <= 0.0;
    }
    result.evaluations.push_back(e);
    if (progress)
      progress("evaluation " + std::to_string(result.evaluations.size()) + ": " + metric + " " + number_text(e.metric) +
               (e.feasible ? "" : " (infeasible)"));
    return score(e);
  };
  // The defaults first (clamped into the box).
  std::vector<double> start;
  tracking::Gains defaults;
  for (const TuneParam& p : space) start.push_back(*gain_field(defaults, p.name));
  const double start_score = evaluate(start);

  if (o.method == TuneMethod::grid) {
    search_grid(space, evaluate);
  } else {
    search_nelder_mead(
        space, start, start_score, o.max_evaluations, [&] { return static_cast<int>(result.evaluations.size()); },
        evaluate);
  }
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < result.evaluations.size(); ++i)
    if (const double s = score(result.evaluations[i]); s < best) best = s, result.best = i;
  result.best_gains = with(space, result.evaluations[result.best].values);
  return result;
}

void write_tune_outputs(const TuneResult& r, const std::vector<TuneParam>& space, const TuneOptions& o,
                        const std::filesystem::path& dir, const std::string& title) {
  output::prepare_directory(dir);
  const std::string metric = core::enum_name(tune_metric_names, o.metric);
  std::vector<std::string> columns{"evaluation"};
  for (const TuneParam& p : space) columns.push_back(p.name);
  columns.insert(columns.end(), {metric, "feasible"});
  core::CsvTable table(columns);
  render::Series series{metric, {}, {}, render::palette::planned, 1.2, false};
  render::Series best{"best feasible so far", {}, {}, render::palette::achieved, 1.6, false};
  double best_so_far = std::numeric_limits<double>::infinity();
  std::vector<std::pair<double, double>> by_first_gain;
  for (std::size_t i = 0; i < r.evaluations.size(); ++i) {
    const TuneEvaluation& e = r.evaluations[i];
    std::vector<double> row{double(i)};
    row.insert(row.end(), e.values.begin(), e.values.end());
    row.push_back(e.metric);
    row.push_back(e.feasible ? 1.0 : 0.0);
    table.add_row(row);
    series.x.push_back(double(i)), series.y.push_back(e.metric);
    if (e.feasible) best_so_far = std::min(best_so_far, e.metric);
    if (std::isfinite(best_so_far)) best.x.push_back(double(i)), best.y.push_back(best_so_far);
    if (!e.values.empty()) by_first_gain.emplace_back(e.values[0], e.metric);
  }
  output::write_file_atomic(dir / "tune.csv", table.text());
  output::write_json_atomic(dir / "gains.json", tracking::to_json(r.best_gains));
  std::vector<render::Panel> panels{{metric + " per evaluation", "evaluation", metric, {series, best}, true}};
  if (!space.empty()) {
    std::sort(by_first_gain.begin(), by_first_gain.end());
    render::Series s{metric, {}, {}, render::palette::planned, 1.0, false};
    for (const auto& [x, y] : by_first_gain) s.x.push_back(x), s.y.push_back(y);
    panels.push_back(
        {metric + " over " + space[0].name + " (all evaluations, sorted)", space[0].name, metric, {s}, false});
  }
  render::write_page(panels, title, dir / "figure_tune.png");
}

}  // namespace calmride::app::sweep
