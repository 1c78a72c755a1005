#include "sweep.hpp"

#include "run_service.hpp"

#include "calmride/core/csv.hpp"
#include "calmride/output/files.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/planner/receding.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "calmride/tracking/feasibility.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <iostream>
#include <map>
#include <set>

namespace calmride::app::sweep {
namespace fs = std::filesystem;

namespace {

// Every key a run's result may hold, each once: results.csv's columns in order,
// then the keys result.json alone holds (objects and bookkeeping). Each result
// writer passes through declared(), so a key and its column cannot drift apart.
struct ResultKey {
  const char* name;
  bool column = true;
};
constexpr ResultKey kResultKeys[] = {{"id"},
                                     {"scenario"},
                                     {"objective"},
                                     {"mode"},
                                     {"tp"},
                                     {"ts"},
                                     {"weight"},
                                     {"target_time"},
                                     {"controller"},
                                     {"model"},
                                     {"vehicle"},
                                     {"status"},
                                     {"error"},
                                     {"solver"},
                                     {"solver_name"},
                                     {"solver_status"},
                                     {"weight_found"},
                                     {"travel_time_s"},
                                     {"d_ms"},
                                     {"d_ma"},
                                     {"msdv"},
                                     {"msdv_iso_wf"},
                                     {"peak_ax"},
                                     {"peak_ay"},
                                     {"peak_a"},
                                     {"solve_time_s"},
                                     {"step_ms_median"},
                                     {"step_ms_p99"},
                                     {"realtime_margin"},
                                     {"fallbacks"},
                                     {"solver_fallbacks"},
                                     {"verdict"},
                                     {"reason"},
                                     {"rms_lat_error"},
                                     {"max_lat_error"},
                                     {"rms_speed_error"},
                                     {"achieved_d_ms"},
                                     {"achieved_d_ma"},
                                     {"max_friction_use"},
                                     {"msi_30_laps"},
                                     {"achieved_msi_30_laps"},
                                     {"travel_time_on_stations_s"},
                                     {"d_ms_on_stations"},
                                     {"d_ma_on_stations"},
                                     {"disturbances"},
                                     {"seed"},
                                     {"deadline_ms"},
                                     {"completed"},
                                     {"replans"},
                                     {"latency_median_ms"},
                                     {"latency_p99_ms"},
                                     {"deadline_misses"},
                                     {"drive_fallbacks"},
                                     {"plan_jump_mean_m"},
                                     {"plan_jump_max_m"},
                                     {"skid_time_s"},
                                     {"order", false},
                                     {"plan_dir", false},
                                     {"vehicle_overrides", false},
                                     {"planner", false},
                                     {"disturbance_settings", false}};

// `fields` unchanged; a key kResultKeys does not declare is a programming error.
nlohmann::json declared(nlohmann::json fields) {
  for (const auto& item : fields.items()) {
    const auto named = [&](const ResultKey& k) { return item.key() == k.name; };
    if (std::none_of(std::begin(kResultKeys), std::end(kResultKeys), named))
      throw std::logic_error("result key \"" + item.key() + "\" is not declared in kResultKeys");
  }
  return fields;
}

}  // namespace

nlohmann::json RunSpec::to_json() const {
  nlohmann::json j = {{"scenario", scenario},
                      {"objective", planner::to_string(objective)},
                      {"mode", core::enum_name(run_mode_names, mode)},
                      {"vehicle", vehicle},
                      {"vehicle_overrides", vehicle_overrides}};
  if (mode != RunMode::integral) j["tp"] = tp, j["ts"] = ts;
  if (mode == RunMode::drive) {
    j["disturbances"] = disturbances_name, j["disturbance_settings"] = disturbances, j["seed"] = seed;
    if (deadline_ms > 0.0) j["deadline_ms"] = deadline_ms;
  }
  if (weight) j["weight"] = *weight;
  if (target_time) j["target_time"] = *target_time;
  if (controller) j["controller"] = tracking::to_string(*controller), j["model"] = vehicle::to_string(model);
  if (solver) j["solver"] = planner::to_string(*solver);
  if (!planner.empty()) j["planner"] = planner;
  return declared(j);
}

std::string RunSpec::id() const {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a over the canonical (key-sorted) JSON
  for (unsigned char c : json_text(to_json())) h = (h ^ c) * 1099511628211ULL;
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

namespace {

std::vector<std::string> strings(const JsonFields& f, const char* key, std::vector<std::string> fallback) {
  const nlohmann::json* v = f.raw(key);
  if (!v) return fallback;
  if (!v->is_array() || v->empty()) f.fail(key, json_excerpt(*v), "expected a non-empty array of strings");
  std::vector<std::string> out;
  for (const auto& e : *v) {
    if (!e.is_string()) f.fail(key, json_excerpt(e), "expected strings");
    out.push_back(e.get<std::string>());
  }
  return out;
}

// A library parser's InputError re-addressed to `f`'s `key`.
template <class Parse>
auto parsed_at(const JsonFields& f, const std::string& key, const std::string& text, Parse parse) {
  try {
    return parse(text, f.source());
  } catch (const InputError& e) {
    f.fail(key, text, e.problem());
  }
}

// An axis of enum values by name, parsed by the enum's own parser; absent: {fallback}.
template <class E, class Parse>
std::vector<E> choices(const JsonFields& f, const char* key, E fallback, Parse parse) {
  if (!f.has(key)) return {fallback};
  std::vector<E> out;
  for (const std::string& text : strings(f, key, {})) out.push_back(parsed_at(f, key, text, parse));
  return out;
}

RunMode parse_run_mode(const std::string& text, const std::string& source) {
  return core::parse_enum(run_mode_names, text, source, "mode");
}

std::vector<double> numbers(const JsonFields& f, const char* key) {
  const nlohmann::json* v = f.raw(key);
  if (!v) return {};
  if (!v->is_array() || v->empty()) f.fail(key, json_excerpt(*v), "expected a non-empty array of numbers");
  std::vector<double> out;
  for (const auto& e : *v) {
    if (!e.is_number() || !(e.get<double>() > 0.0)) f.fail(key, json_excerpt(e), "expected positive numbers");
    out.push_back(e.get<double>());
  }
  return out;
}

// A numbers axis as optional values: {none} when the config has no such key.
std::vector<std::optional<double>> optional_numbers(const JsonFields& f, const char* key) {
  const std::vector<double> values = numbers(f, key);
  if (values.empty()) return {std::nullopt};
  return {values.begin(), values.end()};
}

// An axis of named settings: [{"name": N, ...fields}, ...] as (N, the fields);
// absent: one entry named `fallback` with no fields. The fields are checked by their reader.
std::vector<std::pair<std::string, nlohmann::json>> named_objects(const JsonFields& f, const char* key,
                                                                  const char* fallback) {
  const nlohmann::json* list = f.raw(key);
  if (!list) return {{fallback, nlohmann::json::object()}};
  if (!list->is_array() || list->empty())
    f.fail(key, json_excerpt(*list), "expected a non-empty array of {\"name\": ..., ...}");
  std::vector<std::pair<std::string, nlohmann::json>> out;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const JsonFields e = f.element(*list, i, key);
    nlohmann::json fields = (*list)[i];
    const std::string name = e.string("name");
    fields.erase("name");
    out.emplace_back(name, fields);
  }
  return out;
}

// A config's or run's "planner" object (the --options object), or an empty one.
nlohmann::json planner_object(const JsonFields& f) {
  const nlohmann::json* p = f.raw("planner");
  if (!p) return nlohmann::json::object();
  if (!p->is_object()) f.fail("planner", json_excerpt(*p), "expected a planner options object (docs/PLANNER.md)");
  return *p;
}

// The same service as `calmride plan`: scenario "planner" objects apply here too.
app::PlanSpec plan_spec_of(const RunSpec& run) {
  app::PlanSpec spec;
  spec.source = "run " + run.id();  // also names the request
  spec.scenario = scenarios::parse_scenario_ref(run.scenario);
  spec.objective = run.objective;
  spec.weight = run.weight;
  spec.request.mode = run.mode == RunMode::integral ? planner::PlanMode::integral : planner::PlanMode::rh;
  spec.request.preview_time = run.tp, spec.request.sampling_time = run.ts;
  spec.request.target_time = run.target_time;
  spec.solver = run.solver;
  spec.options = run.planner;
  return spec;
}

app::TrackSpec track_spec_of(const RunSpec& run) {
  app::TrackSpec track;
  track.vehicle = vehicle::vehicle_params_from_json(run.vehicle_overrides, "vehicle " + run.vehicle);
  track.model = run.model;
  track.controller = *run.controller;
  return track;
}

// Everything a run names is checked before any run starts; `f` is where the
// run came from (an element of "runs", or the grid's top level), `key` maps a
// run field to that object's key. Each scenario is loaded once (`loaded`).
void check(const RunSpec& r, const JsonFields& f, const std::function<std::string(const std::string&)>& key,
           std::set<std::string>& loaded) {
  try {  // the run service's own rules, re-addressed to the config's field
    app::validate(plan_spec_of(r));
  } catch (const InputError& e) {
    f.fail(key("weight"), e.value(), e.problem());
  }
  if (!r.planner.empty()) {
    planner::PlannerOptions options;
    planner::apply_options_json(r.planner, f.source() + " (planner)", options);
  }
  if (loaded.insert(r.scenario).second) {
    try {
      scenarios::load_scenario(r.scenario);
    } catch (const InputError& e) {
      if (e.source() != scenarios::parse_scenario_ref(r.scenario).name_or_path && e.source() != r.scenario)
        throw;  // a scenario file with a bad field: that file's error
      f.fail(key("scenario"), r.scenario, e.problem());
    }
  }
  if (r.mode != RunMode::integral) planner::receding_options_from(r.tp, r.ts, f.source());
  if (r.mode == RunMode::drive) {
    try {
      tracking::disturbances_from_json(r.disturbances, f.source() + " (disturbances " + r.disturbances_name + ")");
    } catch (const InputError& e) {
      f.fail(key("disturbances"), r.disturbances_name, e.problem());
    }
    if (r.deadline_ms < 0.0) f.fail(key("deadline_ms"), number_text(r.deadline_ms), "must not be negative");
  }
  vehicle::vehicle_params_from_json(r.vehicle_overrides, f.source() + " (vehicle " + r.vehicle + ")");
}

}  // namespace

namespace {

// One element of "runs": its fields onto a RunSpec (checked by the caller).
RunSpec listed_run(const JsonFields& r) {
  RunSpec spec;
  spec.scenario = r.string("scenario", spec.scenario);
  // a road selection, as --road and --lane (OpenDRIVE) or --lanelet and --planning-problem (CommonRoad)
  if (r.has("road") || r.has("lane") || r.has("lanelet") || r.has("planning_problem")) {
    scenarios::ScenarioRef ref = scenarios::parse_scenario_ref(spec.scenario);
    const auto ids = [](const char* field) {
      return [field](const std::string& text, const std::string& source) {
        return scenarios::parse_road_ids(text, source, field);
      };
    };
    if (r.has("road")) ref.selection.roads = parsed_at(r, "road", r.string("road"), ids("road"));
    if (r.has("lanelet")) ref.selection.lanelets = parsed_at(r, "lanelet", r.string("lanelet"), ids("lanelet"));
    if (r.has("planning_problem")) ref.selection.planning_problem = r.string("planning_problem");
    if (r.has("lane"))
      ref.selection.lane = parsed_at(r, "lane", std::to_string(r.integer("lane", 0)),
                                     [](const std::string& lane, const std::string& source) {
                                       return scenarios::checked_lane_id(std::stol(lane), source);
                                     });
    spec.scenario = scenarios::to_string(ref);
  }
  if (r.has("objective")) spec.objective = parsed_at(r, "objective", r.string("objective"), planner::parse_objective);
  if (r.has("mode")) spec.mode = parsed_at(r, "mode", r.string("mode"), parse_run_mode);
  spec.tp = r.number("tp", 0.0), spec.ts = r.number("ts", 0.0);
  spec.weight = r.optional_number("weight");
  spec.target_time = r.optional_number("target_time");
  if (r.has("controller"))
    spec.controller = parsed_at(r, "controller", r.string("controller"), tracking::parse_controller);
  if (r.has("model")) spec.model = parsed_at(r, "model", r.string("model"), vehicle::parse_model);
  spec.vehicle = r.string("vehicle", spec.vehicle);
  if (r.has("solver")) spec.solver = parsed_at(r, "solver", r.string("solver"), planner::parse_solver_choice);
  spec.planner = planner_object(r);
  if (const nlohmann::json* v = r.raw("vehicle_overrides")) spec.vehicle_overrides = *v;
  if (spec.mode == RunMode::drive && !spec.controller) spec.controller = tracking::Controller::stanley;
  if (const nlohmann::json* d = r.raw("disturbances")) {
    if (!d->is_object()) r.fail("disturbances", json_excerpt(*d), "expected a disturbances object (docs/TRACKING.md)");
    spec.disturbances = *d, spec.disturbances_name = "custom";
  }
  spec.seed = static_cast<std::uint64_t>(r.integer("seed", 1));
  spec.deadline_ms = r.number("deadline_ms", 0.0);
  r.reject_unknown_keys();
  return spec;
}

using NamedObjects = std::vector<std::pair<std::string, nlohmann::json>>;

// A cartesian config's axes, read and checked.
struct Grid {
  std::vector<std::string> scenarios;
  std::vector<planner::Objective> objectives;
  std::vector<RunMode> modes;
  std::vector<std::optional<tracking::Controller>> controllers{std::nullopt};  // none: plan only
  std::vector<vehicle::Model> models{vehicle::Model::tire};
  NamedObjects disturbances, vehicles{{"nominal", nlohmann::json::object()}};
  std::vector<std::uint64_t> seeds{1};
  std::vector<std::pair<double, double>> previews;
  std::vector<std::optional<double>> weights, targets;  // {none} when the config has no such axis
  double deadline_ms = 0.0;
  std::optional<planner::SolverChoice> solver;  // one solver for the whole grid
  nlohmann::json planner;                       // and one set of planner options
};

std::vector<std::uint64_t> seeds_of(const JsonFields& f) {
  const nlohmann::json* v = f.raw("seeds");
  if (!v) return {1};
  if (!v->is_array() || v->empty()) f.fail("seeds", json_excerpt(*v), "expected a non-empty array of seeds");
  std::vector<std::uint64_t> seeds;
  for (const auto& e : *v) {
    if (!e.is_number_integer() || e.get<std::int64_t>() < 0)
      f.fail("seeds", json_excerpt(e), "expected non-negative integers");
    seeds.push_back(e.get<std::uint64_t>());
  }
  return seeds;
}

std::vector<std::pair<double, double>> previews_of(const JsonFields& f) {
  std::vector<std::pair<double, double>> previews;
  if (const nlohmann::json* p = f.raw("preview")) {
    if (!p->is_array() || p->empty()) f.fail("preview", json_excerpt(*p), "expected [[tp, ts], ...]");
    for (const auto& e : *p) {
      if (!e.is_array() || e.size() != 2 || !e[0].is_number() || !e[1].is_number())
        f.fail("preview", json_excerpt(e), "expected [tp, ts]");
      previews.emplace_back(e[0].get<double>(), e[1].get<double>());
    }
  }
  return previews;
}

Grid grid_of(const JsonFields& f) {
  Grid g;
  g.scenarios = strings(f, "scenarios", {"a12-exit"});
  g.objectives = choices(f, "objectives", planner::Objective::ms, planner::parse_objective);
  g.modes = choices(f, "modes", RunMode::integral, parse_run_mode);
  g.disturbances = named_objects(f, "disturbances", "none");  // drive axes: disturbance settings and noise seeds
  g.seeds = seeds_of(f);
  g.deadline_ms = f.number("deadline_ms", 0.0);
  if (f.has("solver")) g.solver = parsed_at(f, "solver", f.string("solver"), planner::parse_solver_choice);
  g.planner = planner_object(f);
  g.previews = previews_of(f);
  g.weights = optional_numbers(f, "weights"), g.targets = optional_numbers(f, "target_times");
  if (f.has("track")) {
    const JsonFields t = f.object("track");
    const std::vector<tracking::Controller> controllers =
        choices(t, "controllers", tracking::Controller::stanley, tracking::parse_controller);
    g.controllers.assign(controllers.begin(), controllers.end());
    g.models = choices(t, "models", vehicle::Model::tire, vehicle::parse_model);
    g.vehicles = named_objects(t, "vehicles", "nominal");
    t.reject_unknown_keys();
  }
  for (RunMode receding : {RunMode::rh, RunMode::drive})
    if (std::find(g.modes.begin(), g.modes.end(), receding) != g.modes.end() && g.previews.empty())
      f.fail("preview", "",
             std::string("mode ") + core::enum_name(run_mode_names, receding) + " needs preview pairs [tp, ts]");
  return g;
}

// Every run once per value values(run) gives, set by set(run, value): the newest axis varies fastest.
template <class Values, class Set>
std::vector<RunSpec> times_axis(const std::vector<RunSpec>& runs, Values values, Set set) {
  std::vector<RunSpec> out;
  for (const RunSpec& r : runs)
    for (const auto& v : values(r)) {
      RunSpec next = r;
      set(next, v);
      out.push_back(std::move(next));
    }
  return out;
}

// The grid's runs, scenarios outermost and seeds innermost. Previews apply to rh and
// drive, disturbances and seeds to drive only; a drive is always tracked.
std::vector<RunSpec> grid_runs(const Grid& g) {
  RunSpec base;
  base.solver = g.solver, base.planner = g.planner;
  std::vector<RunSpec> runs{base};
  const auto all = [](const auto& values) {
    return [&values](const RunSpec&) -> const auto& { return values; };
  };
  runs = times_axis(runs, all(g.scenarios), [](RunSpec& r, const std::string& v) { r.scenario = v; });
  runs = times_axis(runs, all(g.objectives), [](RunSpec& r, planner::Objective v) { r.objective = v; });
  runs = times_axis(runs, all(g.modes), [](RunSpec& r, RunMode v) { r.mode = v; });
  const std::vector<std::pair<double, double>> no_preview{{0.0, 0.0}};
  runs = times_axis(
      runs, [&](const RunSpec& r) -> const auto& { return r.mode != RunMode::integral ? g.previews : no_preview; },
      [](RunSpec& r, const std::pair<double, double>& v) { r.tp = v.first, r.ts = v.second; });
  runs = times_axis(runs, all(g.weights), [](RunSpec& r, std::optional<double> v) { r.weight = v; });
  runs = times_axis(runs, all(g.targets), [](RunSpec& r, std::optional<double> v) { r.target_time = v; });
  runs =
      times_axis(runs, all(g.controllers), [](RunSpec& r, std::optional<tracking::Controller> v) { r.controller = v; });
  runs = times_axis(runs, all(g.models), [](RunSpec& r, vehicle::Model v) { r.model = v; });
  runs = times_axis(runs, all(g.vehicles), [](RunSpec& r, const std::pair<std::string, nlohmann::json>& v) {
    r.vehicle = v.first, r.vehicle_overrides = v.second;
  });
  const NamedObjects none{{"none", nlohmann::json::object()}};
  runs = times_axis(
      runs, [&](const RunSpec& r) -> const auto& { return r.mode == RunMode::drive ? g.disturbances : none; },
      [](RunSpec& r, const std::pair<std::string, nlohmann::json>& v) {
        r.disturbances_name = v.first, r.disturbances = v.second;
      });
  const std::vector<std::uint64_t> one_seed{1};
  runs = times_axis(
      runs, [&](const RunSpec& r) -> const auto& { return r.mode == RunMode::drive ? g.seeds : one_seed; },
      [](RunSpec& r, std::uint64_t v) { r.seed = v; });
  for (RunSpec& r : runs)
    if (r.mode == RunMode::drive) {
      if (!r.controller) r.controller = tracking::Controller::stanley;
      r.deadline_ms = g.deadline_ms;
    }
  return runs;
}

// A grid's number of runs, counted from its axes without expanding it (in double: no
// overflow), as grid_runs would make them.
double run_count(const Grid& g) {
  double per_scenario_objective = 0.0;
  for (RunMode m : g.modes) {
    double n = m == RunMode::integral ? 1.0 : static_cast<double>(g.previews.size());
    if (m == RunMode::drive) n *= static_cast<double>(g.disturbances.size()) * static_cast<double>(g.seeds.size());
    per_scenario_objective += n;
  }
  const std::size_t axes[] = {g.scenarios.size(),   g.objectives.size(), g.weights.size(), g.targets.size(),
                              g.controllers.size(), g.models.size(),     g.vehicles.size()};
  double count = per_scenario_objective;
  for (std::size_t a : axes) count *= static_cast<double>(a);
  return count;
}

}  // namespace

std::vector<RunSpec> expand(const nlohmann::json& config, const std::string& source) {
  const JsonFields f(config, source, "");
  f.string("name", "");
  std::vector<RunSpec> out;
  std::set<std::string> loaded;                      // scenarios already checked
  if (const nlohmann::json* list = f.raw("runs")) {  // explicit list
    if (!list->is_array() || list->empty()) f.fail("runs", json_excerpt(*list), "expected a non-empty array of runs");
    if (list->size() > static_cast<std::size_t>(kMaxRuns))
      f.fail("runs", std::to_string(list->size()) + " runs",
             "more runs than a sweep takes (at most " + std::to_string(kMaxRuns) + "): split it into several configs");
    for (std::size_t i = 0; i < list->size(); ++i) {
      const JsonFields r = f.element(*list, i, "runs");
      RunSpec spec = listed_run(r);
      check(
          spec, r, [](const std::string& field) { return field; }, loaded);
      spec.order = static_cast<int>(out.size());
      out.push_back(spec);
    }
    f.reject_unknown_keys();
    return out;
  }
  const Grid grid = grid_of(f);
  if (const double count = run_count(grid); count > kMaxRuns)
    f.fail("", core::fixed(count, 0) + " runs",
           "the grid has more runs than a sweep takes (at most " + std::to_string(kMaxRuns) +
               "): split it into several configs");
  const auto key = [](const std::string& field) {  // a run field's key in the grid
    if (field == "weight") return std::string("weights");
    return field == "solver" || field == "disturbances" || field == "deadline_ms" ? field : field + "s";
  };
  for (RunSpec& r : grid_runs(grid)) {
    check(r, f, key, loaded);
    r.order = static_cast<int>(out.size());
    out.push_back(std::move(r));
  }
  f.reject_unknown_keys();
  // Validate every vehicle variation once, up front.
  for (const auto& [name, overrides] : grid.vehicles)
    vehicle::vehicle_params_from_json(overrides, source + " (vehicle " + name + ")");
  return out;
}

Shard parse_shard(const std::string& text, const std::string& source) {
  Shard s;
  const auto slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t used_index = 0, used_count = 0;  // all of each part must be the number ("0/1/2" is not 0/1)
    const std::string index = text.substr(0, slash), count = text.substr(slash + 1);
    s.index = std::stoi(index, &used_index);
    s.count = std::stoi(count, &used_count);
    if (used_index != index.size() || used_count != count.size()) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw InputError(source, "shard", text, "expected I/N, e.g. 0/4");
  }
  if (s.count < 1 || s.index < 0 || s.index >= s.count) throw InputError(source, "shard", text, "needs 0 <= I < N");
  return s;
}

std::vector<RunSpec> select_shard(const std::vector<RunSpec>& runs, const Shard& shard) {
  std::vector<RunSpec> out;
  for (std::size_t k = 0; k < runs.size(); ++k)
    if (static_cast<int>(k % static_cast<std::size_t>(shard.count)) == shard.index) out.push_back(runs[k]);
  return out;
}

namespace {

// The planner in the loop: the car that drives is the one planned for, as `calmride drive` does with a vehicle file.
app::DriveResult drive_run(const RunSpec& run, const app::PlanSpec& spec) {
  app::DriveSpec d;
  d.plan = spec;
  d.plan.request.mode = planner::PlanMode::rh;
  d.track = track_spec_of(run);
  app::set_car(d, d.track.vehicle);
  d.disturbances = run.disturbances, d.seed = run.seed, d.deadline_ms = run.deadline_ms;
  return app::drive(d);
}

nlohmann::json drive_fields(const app::DriveResult& drive) {
  const nlohmann::json st = output::replan_statistics(drive.replans);
  return declared({{"replans", st["replans"]},
                   {"latency_median_ms", st["latency_ms"]["median"]},
                   {"latency_p99_ms", st["latency_ms"]["p99"]},
                   {"deadline_misses", st["deadline_misses"]},
                   {"drive_fallbacks", st["fallbacks"]},
                   {"plan_jump_mean_m", st["plan_jump"]["offset_mean_m"]},
                   {"plan_jump_max_m", st["plan_jump"]["offset_max_m"]},
                   {"skid_time_s", drive.tracked.report.skid_time},
                   {"completed", drive.tracked.log.completed()}});
}

nlohmann::json plan_fields(const planner::Plan& plan) {
  const planner::ComfortMetrics& m = plan.metrics;
  nlohmann::json j = {{"status", plan.solver.success ? "ok" : "not_converged"},
                      {"solver_status", plan.solver.status},
                      {"solver_name", plan.solver.name},
                      {"weight_found", plan.weight},
                      {"travel_time_s", m.travel_time},
                      {"solve_time_s", plan.solver.solve_time_s},
                      {"msi_30_laps", planner::final_msi(planner::planned_motion(plan), {}, 30)}};
  j.update(planner::metrics_json(m));
  return declared(j);
}

// Step times, and the same motion on the integral problem's stations: D and T that compare with the integral
// planner's.
nlohmann::json receding_fields(const planner::Plan& plan, const app::PlanSpec& spec) {
  const scenarios::Route route = app::route_of(plan, spec.source);
  const planner::Plan on = planner::on_route_stations(plan, route, app::planner_options(spec, route).comfort);
  return declared({{"step_ms_median", plan.receding->step_ms_median},
                   {"step_ms_p99", plan.receding->step_ms_p99},
                   {"realtime_margin", plan.receding->realtime_margin()},
                   {"fallbacks", plan.receding->fallbacks},
                   {"solver_fallbacks", plan.receding->solver_fallbacks},
                   {"travel_time_on_stations_s", on.travel_time()},
                   {"d_ms_on_stations", on.metrics.d_ms},
                   {"d_ma_on_stations", on.metrics.d_ma}});
}

nlohmann::json verdict_fields(const tracking::FeasibilityReport& f) {
  nlohmann::json j = {{"verdict", f.feasible ? "feasible" : "infeasible"},
                      {"reason", f.reasons.empty() ? "" : f.reasons.front()},
                      {"rms_lat_error", f.rms_lateral_error},
                      {"max_lat_error", f.max_lateral_error},
                      {"rms_speed_error", f.rms_speed_error},
                      {"achieved_d_ms", f.d_ms.achieved},
                      {"achieved_d_ma", f.d_ma.achieved},
                      {"max_friction_use", f.max_friction_use}};
  if (f.sickness) j["achieved_msi_30_laps"] = f.sickness->msi_laps.achieved;
  return declared(j);
}

}  // namespace

nlohmann::json execute_run(const RunSpec& run, const fs::path& plan_dir) {
  nlohmann::json result = run.to_json();
  result.update(declared({{"id", run.id()}, {"order", run.order}}));
  try {
    const app::PlanSpec spec = plan_spec_of(run);
    std::optional<app::DriveResult> drive;
    if (run.mode == RunMode::drive) drive = drive_run(run, spec), result.update(drive_fields(*drive));
    const planner::Plan plan = drive ? drive->executed : app::plan(spec);
    result.update(plan_fields(plan));
    if (!plan_dir.empty()) {
      output::RunDirectory(plan_dir).write_plan(plan);
      result.update(declared({{"plan_dir", (fs::path("runs") / run.id()).string()}}));  // relative to the sweep
    }
    if (plan.receding && !drive) result.update(receding_fields(plan, spec));
    if (drive)
      result.update(verdict_fields(drive->tracked.report));
    else if (run.controller)
      result.update(verdict_fields(app::track(plan, app::route_of(plan, spec.source), track_spec_of(run)).report));
  } catch (const std::exception& e) {
    result.update(declared({{"status", "failed"}, {"error", e.what()}}));
  }
  return result;
}

namespace {
fs::path result_path(const fs::path& out, const std::string& id) { return out / "runs" / id / "result.json"; }
}  // namespace

SweepSummary run_sweep(const std::vector<RunSpec>& runs, const fs::path& out, int jobs,
                       const std::function<void(const std::string&)>& progress, bool keep_plans) {
  const auto start = std::chrono::steady_clock::now();
  output::prepare_directory(out);
  nlohmann::json expected = nlohmann::json::array();
  for (const RunSpec& r : runs) expected.push_back(r.id());
  output::write_json_atomic(out / "sweep.json", {{"expected", expected}});
  SweepSummary summary;
  summary.total = static_cast<int>(runs.size());
  std::vector<const RunSpec*> pending;
  std::set<std::string> seen;
  for (const RunSpec& r : runs) {
    if (!seen.insert(r.id()).second || fs::exists(result_path(out, r.id()))) {  // resumable: done before
      ++summary.skipped;
      continue;
    }
    pending.push_back(&r);
  }
  std::map<pid_t, const RunSpec*> running;
  std::size_t next = 0;
  int finished = 0;
  auto report = [&] {
    if (!progress) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double eta =
        finished > 0 ? elapsed / finished * static_cast<double>(pending.size() - static_cast<std::size_t>(finished))
                     : 0.0;
    char line[160];
    std::snprintf(line, sizeof line, "%d/%zu runs done (%d skipped, %d failed), %.0f s elapsed, ETA %.0f s", finished,
                  pending.size(), summary.skipped, summary.failed, elapsed, eta);
    progress(line);
  };
  while (next < pending.size() || !running.empty()) {
    while (next < pending.size() && static_cast<int>(running.size()) < std::max(1, jobs)) {
      const RunSpec* r = pending[next++];
      std::cout.flush();  // nothing buffered is written twice
      std::fflush(nullptr);
      const pid_t pid = ::fork();
      if (pid == 0) {  // child: one run, its result written whole, then leave without unwinding the parent's state
        int code = 0;
        try {
          output::write_json_atomic(result_path(out, r->id()),
                                    execute_run(*r, keep_plans ? result_path(out, r->id()).parent_path() : fs::path()));
        } catch (...) {
          code = 1;
        }
        std::fflush(nullptr);
        ::_exit(code);
      }
      if (pid < 0) throw std::runtime_error("fork failed");
      running[pid] = r;
    }
    int status = 0;
    const pid_t done = ::waitpid(-1, &status, 0);
    if (done <= 0) continue;
    const RunSpec* r = running[done];
    running.erase(done);
    ++finished;
    const fs::path file = result_path(out, r->id());
    if (!fs::exists(file)) {  // the child died before writing: record why
      nlohmann::json crashed = r->to_json();
      const std::string why =
          WIFSIGNALED(status) ? "crashed with signal " + std::to_string(WTERMSIG(status)) : "exited without a result";
      crashed.update(declared({{"id", r->id()}, {"status", "failed"}, {"error", why}}));
      output::write_json_atomic(file, crashed);
    }
    if (read_json_file(file.string()).value("status", "") == "failed")
      ++summary.failed;
    else
      ++summary.done;
    report();
  }
  write_results_csv(read_results(out), out / "results.csv");
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

namespace {
// In the config's expansion order; results from before it was recorded last; ties by id.
void sort_results(std::vector<nlohmann::json>& results) {
  auto key = [](const nlohmann::json& r) {
    const nlohmann::json* order = r.contains("order") && r["order"].is_number_integer() ? &r["order"] : nullptr;
    return std::make_pair(order ? order->get<long>() : std::numeric_limits<long>::max(), r.value("id", std::string()));
  };
  std::sort(results.begin(), results.end(),
            [&](const nlohmann::json& a, const nlohmann::json& b) { return key(a) < key(b); });
}
}  // namespace

std::vector<nlohmann::json> read_results(const fs::path& dir) {
  std::vector<nlohmann::json> results;
  if (!fs::exists(dir / "runs")) return results;
  for (const auto& entry : fs::directory_iterator(dir / "runs"))
    if (fs::exists(entry.path() / "result.json"))
      results.push_back(read_json_file((entry.path() / "result.json").string()));
  sort_results(results);
  return results;
}

void write_results_csv(const std::vector<nlohmann::json>& results, const fs::path& path) {
  std::vector<std::string> columns;
  for (const ResultKey& k : kResultKeys)
    if (k.column) columns.push_back(k.name);
  std::string text;
  for (std::size_t i = 0; i < columns.size(); ++i) text += (i ? "," : "") + columns[i];
  text += "\n";
  for (const nlohmann::json& r : results) {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (i) text += ",";
      const auto it = r.find(columns[i]);
      if (it == r.end() || it->is_null()) continue;
      if (it->is_number()) {
        text += core::format_number(it->get<double>());
      } else {
        std::string s = it->is_string() ? it->get<std::string>() : it->dump();
        std::string quoted = "\"";
        for (char c : s) quoted += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
        text += quoted + "\"";
      }
    }
    text += "\n";
  }
  output::write_file_atomic(path, text);
}

MergeReport merge(const std::vector<fs::path>& dirs, const fs::path& out) {
  MergeReport report;
  std::map<std::string, nlohmann::json> by_id;
  std::map<std::string, int> count;
  std::set<std::string> expected;
  for (const fs::path& dir : dirs) {
    if (!fs::exists(dir / "sweep.json")) throw InputError(dir.string(), "sweep.json", "", "not a sweep directory");
    const nlohmann::json sweep = read_json_file((dir / "sweep.json").string());  // kept alive for the loop
    for (const auto& id : sweep.at("expected")) expected.insert(id.get<std::string>());
    for (const nlohmann::json& r : read_results(dir)) {
      const std::string id = r.at("id").get<std::string>();
      if (++count[id] == 2) report.duplicates.push_back(id);
      by_id.emplace(id, r);
    }
  }
  for (const std::string& id : expected)
    if (!by_id.count(id)) report.missing.push_back(id);
  std::vector<nlohmann::json> results;
  for (const auto& [id, r] : by_id) results.push_back(r);
  sort_results(results);
  report.runs = static_cast<int>(results.size());
  output::prepare_directory(out);
  write_results_csv(results, out / "results.csv");
  return report;
}

}  // namespace calmride::app::sweep
