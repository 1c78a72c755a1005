// The calmride Python module: conversion only. Python values become the run
// service's specs, its results become numpy arrays (one copy, read-only) and
// dicts (the JSON the CLI writes, through Python's json module, which keeps
// every double exactly). The GIL is released while C++ works; progress
// callbacks take it back to let Ctrl-C (KeyboardInterrupt) stop a long call.
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/output/files.hpp"
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/comfort.hpp"
#include "calmride/planner/sickness.hpp"
#include "calmride/render/run_data.hpp"
#include "run_service.hpp"
#include "sickness.hpp"
#include "sweep.hpp"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>

namespace py = pybind11;
using namespace calmride;
namespace fs = std::filesystem;

namespace {

const char* const kPython = "python call";  // the source of keyword arguments in messages

// Thrown from a progress callback when Python has a pending KeyboardInterrupt.
struct Interrupted : std::exception {
  const char* what() const noexcept override { return "interrupted"; }
};

// Lets Python handle pending signals; throws Interrupted if one raised.
void check_signals() {
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() != 0) {
    PyErr_Clear();  // raised again as KeyboardInterrupt once C++ has unwound
    throw Interrupted{};
  }
}

py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(json_text(j)); }

nlohmann::json from_python(const py::handle& value, const std::string& what) {
  const std::string text =
      py::module_::import("json").attr("dumps")(value, py::arg("allow_nan") = false).cast<std::string>();
  return parse_json_text(text, what);
}

// A dict, or the path of a JSON file.
nlohmann::json object_or_file(const py::object& value, const std::string& what) {
  if (py::isinstance<py::dict>(value)) return from_python(value, what);
  return read_json_file(py::str(value).cast<std::string>());
}

py::array_t<double> readonly_array(const std::vector<double>& values) {
  py::array_t<double> a(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), a.mutable_data());
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

py::dict columns_of(const core::CsvTable& table) {
  py::dict d;
  for (std::size_t i = 0; i < table.columns().size(); ++i)
    d[py::str(table.columns()[i])] = readonly_array(table.column(i));
  return d;
}

py::array_t<double> column_of(const core::CsvTable& table, const std::string& name) {
  const std::vector<std::string>& columns = table.columns();
  const std::size_t i = static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) - columns.begin());
  return readonly_array(table.column(i));
}

std::vector<double> to_vector(const py::array_t<double, py::array::c_style | py::array::forcecast>& a,
                              const char* name) {
  if (a.ndim() != 1)
    throw InputError(kPython, name, std::to_string(a.ndim()) + " dimensions", "expected a one-dimensional array");
  std::vector<double> values(a.data(), a.data() + a.size());
  for (std::size_t k = 0; k < values.size(); ++k)  // NaN in, NaN out is no answer: say where
    if (!std::isfinite(values[k]))
      throw InputError(kPython, std::string(name) + "[" + std::to_string(k) + "]", number_text(values[k]),
                       "must be a finite number");
  return values;
}

struct Scenario {
  scenarios::Scenario scenario;
  scenarios::ScenarioRef ref;  // the name or path it was loaded from, with its road selection (what a plan records)
};

// A text argument: a str (or an os.PathLike) as UTF-8 without NUL; InputError naming it otherwise
// (bytes, a lone surrogate, a NUL that would cut a path short).
std::string text_argument(const py::handle& value, const std::string& name) {
  py::object text = py::reinterpret_borrow<py::object>(value);
  if (py::hasattr(text, "__fspath__")) text = text.attr("__fspath__")();
  const std::string shown = py::repr(text).cast<std::string>();
  if (!py::isinstance<py::str>(text)) throw InputError(kPython, name, shown, "expected a string");
  std::string out;
  try {
    out = text.cast<std::string>();
  } catch (const py::error_already_set&) {
    throw InputError(kPython, name, shown, "is not valid Unicode text (a lone surrogate)");
  } catch (const py::cast_error&) {
    throw InputError(kPython, name, shown, "is not valid Unicode text (a lone surrogate)");
  }
  if (out.find('\0') != std::string::npos) throw InputError(kPython, name, shown, "holds a NUL character");
  return out;
}

// An id argument: a str or an int (not a bool), as text.
std::string id_argument(const py::handle& value, const std::string& name) {
  if (py::isinstance<py::int_>(value) && !py::isinstance<py::bool_>(value)) return py::str(value).cast<std::string>();
  return text_argument(value, name);
}

// An integer argument within [lo, hi]: an int (not a bool or a float).
long integer_argument(const py::handle& value, const std::string& name, long lo, long hi) {
  const std::string shown = py::repr(value).cast<std::string>();
  if (!py::isinstance<py::int_>(value) || py::isinstance<py::bool_>(value))
    throw InputError(kPython, name, shown, "expected an integer");
  const py::int_ lo_int(lo), hi_int(hi);
  if (value < lo_int || value > hi_int)
    throw InputError(kPython, name, shown,
                     "expected an integer within [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return value.cast<long>();
}

// A scenario argument: a loaded Scenario, or its name, path or reference text.
scenarios::ScenarioRef scenario_ref(const py::object& scenario) {
  if (py::isinstance<Scenario>(scenario)) return scenario.cast<const Scenario&>().ref;
  if (!py::isinstance<py::str>(scenario) && !py::hasattr(scenario, "__fspath__"))
    throw InputError(kPython, "scenario", py::repr(scenario).cast<std::string>(),
                     "expected a Scenario, or a built-in name or a file's path");
  return scenarios::parse_scenario_ref(text_argument(scenario, "scenario"));
}

struct TrackResult {
  planner::Plan plan;
  app::TrackResult result;
  vehicle::VehicleParams vehicle;
  // A trajectory's (track(trajectory=...)): its own lane (lane.csv; save() writes it and the plan then
  // records it) and trajectory.json; null for a plan's drive.
  std::string lane_csv;
  nlohmann::json trajectory;
};

planner::ComfortSettings comfort_settings(const py::object& options) {
  planner::ComfortSettings settings;
  if (!options.is_none())
    core::read_fields(nlohmann::json{{"comfort", object_or_file(options, "comfort options")}}, "comfort options",
                      settings);
  planner::validate(settings, "comfort options");
  return settings;
}

// Step durations from sample times (n + 1 values for n steps) or the durations themselves (n values).
planner::AccelerationSeries series_of(const py::array_t<double>& t_or_dt, const py::array_t<double>& ax,
                                      const py::array_t<double>& ay) {
  planner::AccelerationSeries s{{}, to_vector(ax, "ax"), to_vector(ay, "ay")};
  const std::vector<double> t = to_vector(t_or_dt, "t_or_dt");
  if (t.size() == s.ax.size() + 1)
    for (std::size_t k = 0; k + 1 < t.size(); ++k) s.dt.push_back(t[k + 1] - t[k]);
  else if (t.size() == s.ax.size())
    s.dt = t;
  else
    throw InputError(
        kPython, "t_or_dt", std::to_string(t.size()) + " values",
        "expected len(ax) + 1 sample times or len(ax) step durations (len(ax) = " + std::to_string(s.ax.size()) + ")");
  double total = 0.0;
  for (double dt : s.dt) {
    if (!(dt > 0.0))
      throw InputError(kPython, "t_or_dt", number_text(dt), "step durations must be positive (times increasing)");
    total += dt;
  }
  // The limits of a scored motion (app::check_head_motion): 48 h, 1000 m/s^2.
  if (!(total <= 48.0 * 3600.0))
    throw InputError(kPython, "t_or_dt", number_text(total) + " s", "the series lasts more than 48 h");
  for (const auto& [values, name] : {std::pair{&s.ax, "ax"}, std::pair{&s.ay, "ay"}})
    for (std::size_t k = 0; k < values->size(); ++k)
      if (std::abs((*values)[k]) > 1000.0)
        throw InputError(kPython, std::string(name) + "[" + std::to_string(k) + "]", number_text((*values)[k]),
                         "is above 1000 m/s^2");
  return s;
}

planner::ComfortMetrics metrics(const py::array_t<double>& t_or_dt, const py::array_t<double>& ax,
                                const py::array_t<double>& ay, const py::object& options) {
  const planner::AccelerationSeries s = series_of(t_or_dt, ax, ay);
  const planner::ComfortSettings settings = comfort_settings(options);
  py::gil_scoped_release release;
  return planner::evaluate_comfort(s, settings);
}

planner::HeadMotion head_motion_of(const py::array_t<double>& t,
                                   const py::array_t<double, py::array::c_style | py::array::forcecast>& f,
                                   const py::array_t<double, py::array::c_style | py::array::forcecast>& w) {
  const std::vector<double> times = to_vector(t, "t");
  for (const auto& [a, name] : {std::pair{&f, "specific_force"}, std::pair{&w, "angular_velocity"}})
    if (a->ndim() != 2 || a->shape(1) != 3 || static_cast<std::size_t>(a->shape(0)) != times.size())
      throw InputError(kPython, name, "", "expected an array of shape (len(t), 3)");
  planner::HeadMotion m;
  for (std::size_t k = 0; k < times.size(); ++k)
    m.add(times[k], {f.at(k, 0), f.at(k, 1), f.at(k, 2)}, {w.at(k, 0), w.at(k, 1), w.at(k, 2)});
  return m;
}

void define_comfort(py::module_& m) {
  m.doc() = "Comfort metrics on arrays: the code the planner and the verdicts use.";
  const char* series_doc =
      "t_or_dt: sample times (len(ax) + 1, s) or step durations (len(ax), s); ax, ay: accelerations held over each "
      "step "
      "(m/s^2); options: the planner options' \"comfort\" object (dict or JSON file), default band-pass corners and "
      "tail.";
  const std::pair<const char*, std::pair<double planner::ComfortMetrics::*, const char*>> measures[] = {
      {"d_ms",
       {&planner::ComfortMetrics::d_ms,
        "Frequency-weighted acceleration energy D_MS (m^2/s^3, motion plus zero-input tail). "}},
      {"d_ma", {&planner::ComfortMetrics::d_ma, "Plain acceleration energy D_MA = sum (ax^2 + ay^2) dt (m^2/s^3). "}},
      {"msdv", {&planner::ComfortMetrics::msdv, "Motion sickness dose value sqrt(D_MS) (m/s^1.5). "}},
      {"msdv_iso_wf",
       {&planner::ComfortMetrics::msdv_iso_wf, "MSDV with the ISO 2631-1 Wf weighting on both axes (m/s^1.5). "}}};
  for (const auto& [name, measure] : measures) {
    const double planner::ComfortMetrics::*member = measure.first;
    m.def(
        name,
        [member](const py::array_t<double>& t, const py::array_t<double>& ax, const py::array_t<double>& ay,
                 const py::object& o) { return metrics(t, ax, ay, o).*member; },
        py::arg("t_or_dt"), py::arg("ax"), py::arg("ay"), py::arg("options") = py::none(),
        (std::string(measure.second) + series_doc).c_str());
  }
  m.def(
      "band_pass",
      [](const py::array_t<double>& dt, const py::array_t<double>& u, std::pair<double, double> band_hz,
         bool normalise) {
        // The rules of an acceleration series (dt positive, 48 h, 1000 m/s^2), u as its ax.
        py::array_t<double> zeros(u.size());
        std::fill(zeros.mutable_data(), zeros.mutable_data() + zeros.size(), 0.0);  // created uninitialised
        const planner::AccelerationSeries series = series_of(dt, u, zeros);
        const std::vector<double>&steps = series.dt, &input = series.ax;
        const planner::BandPassFilter filter =
            planner::BandPassFilter::from_band(band_hz.first, band_hz.second, normalise);
        std::vector<double> out(input.size());
        double x[2] = {0.0, 0.0}, next[2];
        for (std::size_t k = 0; k < input.size(); ++k) {
          filter.step(x, input[k], steps[k], next);
          x[0] = next[0], x[1] = next[1];
          out[k] = x[0];
        }
        return readonly_array(out);
      },
      py::arg("dt"), py::arg("u"), py::arg("band_hz"), py::arg("normalise") = true,
      "The planner's band-pass K s / ((tau1 s + 1)(tau2 s + 1)) under exact zero-order hold: u held for dt[k] (s), "
      "output at "
      "the end of each step; band_hz = (high-pass corner, low-pass corner) in Hz; normalise: unit peak gain.");
  m.def(
      "msi",
      [](const py::array_t<double>& t, const py::array_t<double, py::array::c_style | py::array::forcecast>& f,
         const py::array_t<double, py::array::c_style | py::array::forcecast>& w, const std::string& model, int laps) {
        const planner::HeadMotion motion = head_motion_of(t, f, w);
        app::check_head_motion(
            motion, laps, kPython, [](std::size_t k) { return "sample " + std::to_string(k); }, kPython);
        const planner::SicknessParams params =
            planner::SicknessParams::of(planner::parse_sickness_model(model, kPython));
        planner::SicknessIntegration integration;
        integration.laps = laps;
        planner::SicknessTrace trace;
        {
          py::gil_scoped_release release;
          trace = planner::predict_sickness(motion, params, integration);
        }
        py::dict d;
        d["t"] = readonly_array(trace.t), d["msi"] = readonly_array(trace.msi),
        d["conflict"] = readonly_array(trace.conflict);
        return d;
      },
      py::arg("t"), py::arg("specific_force"), py::arg("angular_velocity"), py::arg("model") = "in1",
      py::arg("laps") = 1,
      "Motion sickness incidence (%, subjective vertical conflict model) of a head-frame motion: t (s), specific force "
      "(len(t) x 3, m/s^2, +9.81 on z upright at rest) and angular velocity (len(t) x 3, rad/s); model in1 or "
      "wada2018; the "
      "motion repeated `laps` times. Returns t, msi (%), conflict (m/s^2) at every sample.");
}

// The module docstring and calmride's errors as Python exceptions (InputError with source, field, value).
void define_errors(py::module_& m) {
  m.doc() = "calmride: motion-sickness-aware motion planning and vehicle-dynamics validation (docs/PYTHON.md).";
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<app::PlanningFailure> planning_error(m, "PlanningError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object error = py::reinterpret_borrow<py::object>(input_error.ptr())(e.what());
      error.attr("source") = e.source(), error.attr("field") = e.field(), error.attr("value") = e.value();
      PyErr_SetObject(input_error.ptr(), error.ptr());
    } catch (const output::OutputError& e) {
      input_error(e.what());
    } catch (const app::PlanningFailure& e) {
      planning_error(e.what());
    } catch (const Interrupted&) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
    }
  });
}

// Built-in scenarios, Route, Scenario, load_scenario.
void define_scenarios(py::module_& m) {
  m.def(
      "scenarios",
      [] {
        py::list out;
        for (const scenarios::BuiltinInfo& b : scenarios::builtin_scenarios())
          out.append(py::dict(py::arg("name") = b.name, py::arg("description") = b.description));
        return out;
      },
      "The built-in scenarios: a list of dicts with name and description.");

  py::class_<scenarios::Route> route_class(m, "Route",
                                           "A scenario's route: stations along the lane with their bounds (SI units).");
  route_class.def_property_readonly("length", &scenarios::Route::length, "m")
      .def_property_readonly(
          "summary",
          [](const scenarios::Route& r) {
            const scenarios::RouteSummary s = r.summary();
            return py::dict(py::arg("length") = s.length, py::arg("left_turns") = s.left_turns,
                            py::arg("right_turns") = s.right_turns, py::arg("roundabouts") = s.roundabouts,
                            py::arg("min_radius") = s.min_radius, py::arg("stations") = s.stations);
          },
          "length (m), left_turns, right_turns, roundabouts, min_radius (m), stations")
      .def_property_readonly(
          "columns", [](const scenarios::Route& r) { return columns_of(output::route_table(r)); },
          "route.csv's columns as arrays: s, x, y, heading, curvature, y_min, y_max, v_min, v_max");
  for (const std::string& column : output::route_columns())
    route_class.def_property_readonly(
        column.c_str(), [column](const scenarios::Route& r) { return column_of(output::route_table(r), column); });

  py::class_<Scenario>(m, "Scenario", "A validated scenario (road, lane, speed limits).")
      .def_property_readonly("name", [](const Scenario& s) { return s.scenario.name; })
      .def_property_readonly("description", [](const Scenario& s) { return s.scenario.description; })
      .def_property_readonly(
          "source", [](const Scenario& s) { return scenarios::to_string(s.ref); },
          "the built-in name or file it came from, with its road selection")
      .def(
          "route", [](const Scenario& s) { return scenarios::Route(s.scenario); }, "The route with its stations.");
  m.def(
      "load_scenario",
      [](const py::object& name_or_path, const py::object& road, const py::object& lane, const py::object& lanelet,
         const py::object& planning_problem, std::optional<double> centre_band) {
        scenarios::ScenarioRef ref = scenarios::parse_scenario_ref(text_argument(name_or_path, "name_or_path"));
        // ids as "12,7,31" or a list of ids (strings or integers)
        const auto ids = [](const py::object& given, const std::string& field) {
          if (py::isinstance<py::str>(given))
            return scenarios::parse_road_ids(text_argument(given, field), kPython, field);
          if (!py::isinstance<py::iterable>(given) || py::isinstance<py::bytes>(given))
            throw InputError(kPython, field, py::repr(given).cast<std::string>(),
                             "expected \"ID,ID\" or a list of ids");
          std::vector<std::string> out;
          for (const py::handle& id : given)
            for (const std::string& one : scenarios::parse_road_ids(id_argument(id, field), kPython, field))
              out.push_back(one);
          return out;
        };
        if (!road.is_none()) ref.selection.roads = ids(road, "road");
        if (!lane.is_none())
          ref.selection.lane = scenarios::checked_lane_id(integer_argument(lane, "lane", -1000, 1000), kPython);
        if (!lanelet.is_none()) ref.selection.lanelets = ids(lanelet, "lanelet");
        if (!planning_problem.is_none())
          ref.selection.planning_problem = id_argument(planning_problem, "planning_problem");
        if (centre_band) ref.selection.centre_band = scenarios::checked_centre_band(*centre_band, kPython);
        return Scenario{scenarios::load_scenario(ref), ref};
      },
      py::arg("name_or_path"), py::arg("road") = py::none(), py::arg("lane") = py::none(),
      py::arg("lanelet") = py::none(), py::arg("planning_problem") = py::none(), py::arg("centre_band") = py::none(),
      "A built-in scenario by name, a scenario JSON file, an OpenDRIVE file (.xodr) or a CommonRoad scenario; road "
      "(\"12,7\" or a list) and lane (an int) pick an OpenDRIVE route, lanelet (\"3419,3432\" or a list) and "
      "planning_problem a CommonRoad one, centre_band (m, default 0.03) how far it may leave the lanelets' centre "
      "points. InputError names the file, field and value.");
}

// Plan, load_plan, plan.
void define_plans(py::module_& m) {
  py::class_<planner::Plan> plan_class(m, "Plan", "A plan: waypoints, speeds and accelerations at the stations.");
  plan_class
      .def_property_readonly(
          "summary", [](const planner::Plan& p) { return to_python(output::plan_summary(p)); },
          "summary.json as a dict")
      .def_property_readonly(
          "columns", [](const planner::Plan& p) { return columns_of(output::plan_table(p)); },
          "plan.csv's columns as arrays")
      .def_property_readonly("converged", [](const planner::Plan& p) { return p.solver.success; })
      .def(
          "save", [](const planner::Plan& p, const fs::path& dir) { output::RunDirectory(dir).write_plan(p); },
          py::arg("dir"), "Writes plan.csv and summary.json into dir, as `calmride plan` does.");
  const std::vector<std::string> plan_columns = output::plan_table(planner::Plan{}).columns();
  for (const std::string& column : plan_columns)
    plan_class.def_property_readonly(
        column.c_str(), [column](const planner::Plan& p) { return column_of(output::plan_table(p), column); });

  m.def(
      "load_plan", [](const fs::path& dir) { return output::RunDirectory(dir).read_plan(); }, py::arg("dir"),
      "The plan of a run directory (plan.csv and summary.json), as `calmride track` reads it.");
  m.def(
      "load_trajectory",
      [](const py::object& path, const py::object& scenario, std::optional<double> time_step) {
        const scenarios::ScenarioRef ref = scenario_ref(scenario);
        // a lane of its own needs a run directory
        return app::trajectory_run(text_argument(path, "path"), ref, {}, time_step).on_route.plan;
      },
      py::arg("path"), py::arg("scenario"), py::arg("time_step") = py::none(),
      "Another planner's trajectory (CSV t,x,y[,v,heading], or a CommonRoad solution) on a scenario's lane as a "
      "Plan, as `calmride track --trajectory` makes it (docs/TRAJECTORIES.md); scenario: a Scenario or a name/path "
      "(a CommonRoad one with #lanelet=... or #problem=...); time_step: s per step of a CommonRoad solution "
      "(default: a CommonRoad scenario's). track() drives it.");
  m.def(
      "plan",
      [](const py::object& scenario, const std::string& objective, const std::string& mode,
         std::optional<double> weight, std::optional<double> target_time, std::optional<double> tp,
         std::optional<double> ts, const py::object& options, const py::object& solver, bool warm_start,
         bool allow_suboptimal) {
        app::PlanSpec spec;
        spec.source = kPython;
        spec.scenario = scenario_ref(scenario);
        spec.objective = planner::parse_objective(objective, kPython);
        spec.weight = weight;
        spec.request.mode = core::parse_enum(planner::plan_mode_names, mode, kPython, "mode");
        app::require_receding_mode(spec.request.mode, tp || ts || !warm_start, kPython,
                                   "tp, ts and warm_start are for mode=\"rh\"");
        spec.request.target_time = target_time, spec.request.warm_start = warm_start;
        spec.request.source = kPython;
        if (tp) spec.request.preview_time = *tp;
        if (ts) spec.request.sampling_time = *ts;
        if (!options.is_none()) spec.options = object_or_file(options, "options");
        if (!solver.is_none()) spec.options["solver"] = object_or_file(solver, "solver");
        planner::Plan plan;
        {
          py::gil_scoped_release release;
          plan = app::plan(spec, [](const std::string&) { check_signals(); });
        }
        if (!allow_suboptimal) app::require_converged(plan);
        return plan;
      },
      py::arg("scenario"), py::arg("objective") = "ms", py::arg("mode") = "integral", py::arg("weight") = py::none(),
      py::arg("target_time") = py::none(), py::arg("tp") = py::none(), py::arg("ts") = py::none(),
      py::arg("options") = py::none(), py::arg("solver") = py::none(), py::arg("warm_start") = true,
      py::arg("allow_suboptimal") = false,
      "Plans a scenario (Scenario, built-in name or file) as `calmride plan` does: objective ms or ma, mode integral "
      "or rh "
      "(tp, ts: preview and sampling time, s), weight W on travel time or target_time T (s); options: planner options "
      "(dict "
      "or JSON file), solver: its \"solver\" object. PlanningError unless the solver converged (allow_suboptimal to "
      "keep it).");
}

app::TrackSpec track_spec(const std::string& controller, const std::string& model, const py::object& vehicle,
                          const py::object& gains, const py::object& thresholds) {
  app::TrackSpec spec;
  spec.controller = tracking::parse_controller(controller, kPython);
  spec.model = vehicle::parse_model(model, kPython);
  if (!vehicle.is_none()) {
    spec.vehicle = vehicle::vehicle_params_from_json(object_or_file(vehicle, "vehicle"), "vehicle");
    spec.vehicle_given = true;
  }
  if (!gains.is_none()) spec.gains = tracking::gains_from_json(object_or_file(gains, "gains"), "gains");
  if (!thresholds.is_none())
    spec.thresholds = tracking::thresholds_from_json(object_or_file(thresholds, "thresholds"), "thresholds");
  return spec;
}

// TrackResult, track.
void define_tracking(py::module_& m) {
  py::class_<TrackResult>(m, "TrackResult", "A closed-loop drive of a plan and its feasibility verdict.")
      .def_property_readonly(
          "achieved", [](const TrackResult& r) { return columns_of(output::achieved_table(r.result.log)); },
          "achieved.csv's columns as arrays (100 Hz)")
      .def_property_readonly(
          "wheels", [](const TrackResult& r) { return columns_of(output::wheels_table(r.result.log)); },
          "wheels.csv's columns as arrays")
      .def_property_readonly(
          "feasibility", [](const TrackResult& r) { return to_python(tracking::to_json(r.result.report)); },
          "feasibility.json as a dict")
      .def_property_readonly("verdict",
                             [](const TrackResult& r) { return r.result.report.feasible ? "feasible" : "infeasible"; })
      .def_property_readonly("plan", [](const TrackResult& r) { return r.plan; })
      .def(
          "save",
          [](const TrackResult& r, const fs::path& dir) {
            const output::RunDirectory run(dir);
            if (r.trajectory.is_null()) {
              run.write_plan(r.plan);
              run.write_tracking(r.result.log, r.result.report, r.vehicle);
              return;
            }
            planner::Plan plan = r.plan;
            if (!r.lane_csv.empty()) plan.scenario_source = fs::absolute(run.lane_csv()).string();
            run.write_trajectory_run({r.lane_csv, plan, r.trajectory, r.result.log, r.result.report, r.vehicle});
          },
          py::arg("dir"),
          "Writes the plan and the drive (plan.csv, summary.json, achieved.csv, wheels.csv, feasibility.json, "
          "vehicle.json) into dir.");
  m.def(
      "track",
      [](const planner::Plan& plan, const std::string& controller, const std::string& model, const py::object& vehicle,
         const py::object& gains, const py::object& thresholds) {
        const app::TrackSpec spec = track_spec(controller, model, vehicle, gains, thresholds);
        TrackResult r{plan, {}, spec.vehicle, {}, nullptr};
        py::gil_scoped_release release;
        r.result = app::track(plan, app::route_of(plan, "plan"), spec);
        return r;
      },
      py::arg("plan"), py::arg("controller") = "stanley", py::arg("model") = "tire", py::arg("vehicle") = py::none(),
      py::arg("gains") = py::none(), py::arg("thresholds") = py::none(),
      "Drives a plan with a controller (stanley, pure-pursuit, lqr, mpc) on a vehicle model (tire, raycast) as "
      "`calmride "
      "track` "
      "does; vehicle, gains, thresholds: dicts or JSON files.");
  m.def(
      "track",
      [](const py::object& trajectory, const py::object& scenario, std::optional<double> time_step,
         const std::string& controller, const std::string& model, const py::object& vehicle, const py::object& gains,
         const py::object& thresholds) {
        const app::TrackSpec spec = track_spec(controller, model, vehicle, gains, thresholds);
        std::optional<scenarios::ScenarioRef> ref;
        if (!scenario.is_none()) ref = scenario_ref(scenario);
        const std::string file = text_argument(trajectory, "trajectory");
        py::gil_scoped_release release;
        app::TrajectoryRun run = app::track_trajectory(file, ref, "lane.csv", spec, time_step);
        const nlohmann::json check = drives::to_json(run.on_route.check, run.trajectory);
        return TrackResult{std::move(run.on_route.plan), std::move(run.tracked), run.car, std::move(run.lane_csv),
                           check};
      },
      py::kw_only(), py::arg("trajectory"), py::arg("scenario") = py::none(), py::arg("time_step") = py::none(),
      py::arg("controller") = "stanley", py::arg("model") = "tire", py::arg("vehicle") = py::none(),
      py::arg("gains") = py::none(), py::arg("thresholds") = py::none(),
      "Drives another planner's trajectory (CSV or CommonRoad solution) as `calmride track --trajectory` does; with "
      "a CommonRoad scenario its feasibility holds the world checks (road_users, road, goal, start; "
      "docs/VALIDATION.md).");
}

// DriveResult, drive (a planner in the loop).
void define_drive(py::module_& m) {
  py::class_<app::DriveResult>(m, "DriveResult", "A drive with a planner in the loop (calmride drive).")
      .def_property_readonly(
          "executed", [](const app::DriveResult& r) { return r.executed; }, "what was executed (plan.csv) as a Plan")
      .def_property_readonly(
          "achieved", [](const app::DriveResult& r) { return columns_of(output::achieved_table(r.tracked.log)); },
          "achieved.csv's columns as arrays (100 Hz)")
      .def_property_readonly(
          "feasibility", [](const app::DriveResult& r) { return to_python(tracking::to_json(r.tracked.report)); },
          "feasibility.json as a dict")
      .def_property_readonly(
          "verdict", [](const app::DriveResult& r) { return r.tracked.report.feasible ? "feasible" : "infeasible"; })
      .def_property_readonly(
          "statistics", [](const app::DriveResult& r) { return to_python(output::replan_statistics(r.replans)); },
          "summary.json's re-plan statistics (count, latency, deadline misses, fallbacks, plan jumps)")
      .def_property_readonly(
          "replans",
          [](const app::DriveResult& r) {
            py::list out;
            for (const planner::ReplanRecord& p : r.replans) {
              py::dict d;
              d["t"] = p.t, d["latency_ms"] = p.latency_ms, d["status"] = p.status, d["fallback"] = p.fallback;
              d["deadline_miss"] = p.deadline_miss, d["s"] = p.s, d["offset"] = p.offset, d["speed"] = p.speed;
              d["jump_offset"] = p.jump_offset, d["jump_speed"] = p.jump_speed, d["reason"] = p.reason;
              out.append(d);
            }
            return out;
          },
          "replans.csv's rows as dicts")
      .def(
          "save",
          [](const app::DriveResult& r, const fs::path& dir) { app::write_drive(output::RunDirectory(dir), r); },
          py::arg("dir"), "Writes the run directory as `calmride drive` does.");
  m.def(
      "drive",
      [](const py::object& scenario, const std::string& objective, std::optional<double> weight,
         std::optional<double> target_time, double tp, double ts, const std::string& planner_cmd, double replan_period,
         double preview_s, const py::object& disturbances, std::uint64_t seed, double deadline_ms,
         const std::string& controller, const std::string& model, const py::object& vehicle, const py::object& options,
         bool keep_plans) {
        app::DriveSpec spec;
        spec.plan.source = kPython;
        spec.plan.scenario = scenario_ref(scenario);
        spec.plan.objective = planner::parse_objective(objective, kPython);
        spec.plan.weight = weight;
        spec.plan.request.mode = planner::PlanMode::rh, spec.plan.request.target_time = target_time,
        spec.plan.request.source = kPython;
        spec.plan.request.preview_time = tp, spec.plan.request.sampling_time = ts;
        if (!options.is_none()) spec.plan.options = object_or_file(options, "options");
        spec.track.controller = tracking::parse_controller(controller, kPython);
        spec.track.model = vehicle::parse_model(model, kPython);
        if (!vehicle.is_none())
          app::set_car(spec, vehicle::vehicle_params_from_json(object_or_file(vehicle, "vehicle"), "vehicle"));
        if (!disturbances.is_none()) spec.disturbances = object_or_file(disturbances, "disturbances");
        spec.seed = seed, spec.deadline_ms = deadline_ms, spec.keep_plans = keep_plans;
        spec.planner_cmd = planner_cmd, spec.replan_period = replan_period, spec.preview_s = preview_s;
        py::gil_scoped_release release;
        return app::drive(spec, [](const std::string&) { check_signals(); });
      },
      py::arg("scenario"), py::arg("objective") = "ms", py::arg("weight") = py::none(),
      py::arg("target_time") = py::none(), py::arg("tp") = 5.0, py::arg("ts") = 0.2, py::arg("planner_cmd") = "",
      py::arg("replan_period") = 0.2, py::arg("preview_s") = 8.0, py::arg("disturbances") = py::none(),
      py::arg("seed") = 1, py::arg("deadline_ms") = 0.0, py::arg("controller") = "stanley", py::arg("model") = "tire",
      py::arg("vehicle") = py::none(), py::arg("options") = py::none(), py::arg("keep_plans") = false,
      "A planner in the loop as `calmride drive` does: calmride's receding-horizon planner (weight W or target_time T; "
      "tp, ts) "
      "or planner_cmd (docs/PROTOCOL.md); disturbances: dict or JSON file (docs/TRACKING.md); deadline_ms 0: Ts. "
      "PlanningError when an external planner fails the drive.");
}

// evaluate and synth_log (human-drive logs).
void define_human_drives(py::module_& m) {
  m.def(
      "evaluate",
      [](const fs::path& log, const std::string& scenario, const fs::path& out,
         const std::optional<fs::path>& compare) {
        app::Evaluation e;
        {
          py::gil_scoped_release release;
          e = app::evaluate(log, scenario, out, compare.value_or(fs::path()));
        }
        py::dict d;
        d["summary"] = to_python(e.summary);
        d["reconstructed"] = columns_of(drives::reconstruction_table(e.reconstruction));
        return d;
      },
      py::arg("log"), py::arg("scenario") = scenarios::default_scenario_name, py::arg("out"),
      py::arg("compare") = py::none(),
      "Reconstructs a GPS + IMU drive log on its scenario and scores it, as `calmride evaluate` does (writes into "
      "out). "
      "Returns summary (dict) and reconstructed (arrays).");
  m.def(
      "synth_log",
      [](const fs::path& run, const fs::path& out, double gps_rate, double imu_rate, double gps_noise, double imu_noise,
         double imu_bias, std::optional<std::pair<double, double>> outage, unsigned seed) {
        drives::SynthOptions o;
        o.gps_rate = gps_rate, o.imu_rate = imu_rate, o.gps_noise = gps_noise, o.imu_noise = imu_noise,
        o.imu_bias = imu_bias;
        o.outage = outage, o.seed = seed;
        drives::validate(o, kPython);
        py::gil_scoped_release release;
        const tracking::SimLog log = output::RunDirectory(run).read_log();
        output::write_file_atomic(out, drives::synth_log_csv(app::truth_of(log), o, run.string()));
        return out;
      },
      py::arg("run"), py::arg("out"), py::arg("gps_rate") = 10.0, py::arg("imu_rate") = 100.0,
      py::arg("gps_noise") = 0.5, py::arg("imu_noise") = 0.05, py::arg("imu_bias") = 0.02,
      py::arg("outage") = py::none(), py::arg("seed") = 1,
      "A GPS + IMU log (CSV file `out`) from a tracked run directory, as `calmride synth-log` does: rates in Hz, noise "
      "in "
      "m and m/s^2, outage (t0, t1) in s.");
}

// render and plot.
void define_outputs(py::module_& m) {
  m.def(
      "render",
      [](const fs::path& run, const std::optional<fs::path>& out, const std::optional<fs::path>& frames_dir, int width,
         int height, double fps, const std::string& camera, std::optional<double> start, std::optional<double> end,
         const std::string& gl_backend) {
        render::VideoOptions o;
        try {
          o.gl_backend = render::parse_gl_backend(gl_backend);
        } catch (const std::invalid_argument& e) {
          throw InputError(kPython, "gl_backend", gl_backend, "expected auto, egl or osmesa");
        }
        o.width = width, o.height = height, o.fps = fps, o.camera = render::parse_camera(camera, kPython);
        o.start = start, o.end = end, o.mp4 = out.value_or(fs::path()), o.frames_dir = frames_dir.value_or(fs::path());
        o.source = kPython;
        py::gil_scoped_release release;
        const render::VideoStats s = render::render_video(render::load_run(run), o, [](int, int) { check_signals(); });
        py::gil_scoped_acquire gil;
        return py::dict(py::arg("frames") = s.frames, py::arg("total_s") = s.total_s, py::arg("scene_s") = s.scene_s,
                        py::arg("overlay_s") = s.overlay_s, py::arg("encode_s") = s.encode_s,
                        py::arg("backend") = render::to_string(s.backend));
      },
      py::arg("run"), py::arg("out") = py::none(), py::arg("frames_dir") = py::none(), py::arg("width") = 1280,
      py::arg("height") = 720, py::arg("fps") = 30.0, py::arg("camera") = "chase", py::arg("start") = py::none(),
      py::arg("end") = py::none(), py::arg("gl_backend") = "auto",
      "Offscreen video (MP4 file `out`) and/or PNG frames of a run directory, as `calmride render` does; times in s.");
  m.def(
      "plot",
      [](const fs::path& run, const std::vector<fs::path>& compare, const std::string& format,
         const std::optional<fs::path>& out) {
        py::gil_scoped_release release;
        return app::plot(run, compare, format, out.value_or(fs::path()));
      },
      py::arg("run"), py::arg("compare") = std::vector<fs::path>{}, py::arg("format") = "png",
      py::arg("out") = py::none(),
      "The figure of a run's planned vs achieved motion (png, svg or pdf), as `calmride plot` does; returns its path.");
}

// sweep.
void define_sweep(py::module_& m) {
  m.def(
      "sweep",
      [](const py::object& config, const fs::path& out, int jobs, const std::string& shard) {
        const std::string source =
            py::isinstance<py::dict>(config) ? std::string("sweep config") : py::str(config).cast<std::string>();
        const std::vector<app::sweep::RunSpec> all = app::sweep::expand(object_or_file(config, "sweep config"), source);
        const std::vector<app::sweep::RunSpec> mine =
            app::sweep::select_shard(all, app::sweep::parse_shard(shard, kPython));
        std::vector<nlohmann::json> results;
        {
          py::gil_scoped_release release;
          app::sweep::run_sweep(mine, out, jobs, [](const std::string&) { check_signals(); });
          results = app::sweep::read_results(out);
        }
        py::list list;
        for (const nlohmann::json& r : results) list.append(to_python(r));
        return list;
      },
      py::arg("config"), py::arg("out"), py::arg("jobs") = 2, py::arg("shard") = "0/1",
      "Runs a parameter sweep (config: dict or JSON file, docs/STUDIES.md) into out, as `calmride sweep` does; returns "
      "every "
      "run's result as a dict.");
}

}  // namespace

PYBIND11_MODULE(calmride, m) {
  define_errors(m);
  define_scenarios(m);
  define_plans(m);
  define_tracking(m);
  define_drive(m);
  py::module_ comfort = m.def_submodule("comfort");
  define_comfort(comfort);
  define_human_drives(m);
  define_outputs(m);
  define_sweep(m);
}
