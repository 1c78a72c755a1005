// CommonRoad solution files: one planning problem's trajectory of vehicle-model
// states as a Trajectory (times from steps, speeds and headings from the states).
#include "calmride/drives/trajectory.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/input_file.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"

#include <pugixml.hpp>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace calmride::drives {
namespace {

// The solution's trajectory kinds, each with its state element.
constexpr std::pair<const char*, const char*> kKinds[] = {{"pmTrajectory", "pmState"},
                                                          {"ksTrajectory", "ksState"},
                                                          {"stTrajectory", "stState"},
                                                          {"stdTrajectory", "stdState"},
                                                          {"mbTrajectory", "mbState"}};

double number(const pugi::xml_node& state, const char* name, const std::string& source, const std::string& element) {
  const pugi::xml_node c = state.child(name);
  const std::string where = element + "/" + name;
  if (!c) throw InputError(source, where, "", "is missing");
  const std::optional<double> v = core::finite_number(c.text().get());
  if (!v) throw InputError(source, where, std::string("\"") + c.text().get() + "\"", core::kNotADecimalNumber);
  return *v;
}

// The trajectory element of `problem` (the first without one), and its state element's name.
std::pair<pugi::xml_node, const char*> trajectory_of(const pugi::xml_node& root, const std::string& source,
                                                     const std::optional<std::string>& problem) {
  std::string found;
  std::pair<pugi::xml_node, const char*> chosen{pugi::xml_node(), nullptr};
  for (const pugi::xml_node t : root.children())
    for (const auto& [kind, state] : kKinds)
      if (std::strcmp(t.name(), kind) == 0) {
        const std::string id = t.attribute("planningProblem").value();
        if (chosen.first && id == chosen.first.attribute("planningProblem").value())
          throw InputError(source, std::string(kind) + "[planningProblem=" + id + "]", "",
                           "a second trajectory for the same planning problem");
        if (!chosen.first && (!problem || id == *problem)) chosen = {t, state};
        found += (found.empty() ? "" : ", ") + id;
      }
  if (chosen.first) return chosen;
  throw InputError(source, problem ? "--planning-problem" : "CommonRoadSolution", problem.value_or(""),
                   found.empty() ? "has no pm, ks, st, std or mb trajectory"
                                 : "has no trajectory for it (planning problems solved: " + found + ")");
}

}  // namespace

std::optional<int> vehicle_set(const std::string& benchmark_id) {
  const std::string model = benchmark_id.substr(0, benchmark_id.find(':'));
  if (model.size() < 2 || !std::isdigit(static_cast<unsigned char>(model.back()))) return std::nullopt;
  return model.back() - '0';
}

scenarios::Footprint benchmark_footprint(int set, const std::string& source) {
  switch (set) {
    case 1:
      return {4.298, 1.674, 0.0};
    case 2:
      return {4.508, 1.610, 0.0};
    case 3:
      return {4.569, 1.844, 0.0};
    default:
      throw InputError(source, "CommonRoadSolution@benchmark_id", "vehicle set " + std::to_string(set),
                       "CommonRoad's vehicle parameter sets are 1 (Ford Escort), 2 (BMW 320i) and 3 (VW Vanagon)");
  }
}

scenarios::MotionTrack motion_track(const Trajectory& tr) {
  scenarios::MotionTrack m;
  m.t = tr.t, m.x = tr.x, m.y = tr.y, m.v = tr.v;
  m.heading = tr.heading;
  if (m.heading.empty())
    for (std::size_t i = 0; i < tr.x.size(); ++i) {
      const std::size_t a = i == 0 ? 0 : i - 1, b = std::min(i + 1, tr.x.size() - 1);
      m.heading.push_back(std::atan2(tr.y[b] - tr.y[a], tr.x[b] - tr.x[a]));
    }
  return m;
}

Trajectory read_commonroad_solution(const std::filesystem::path& path, double time_step,
                                    const std::optional<std::string>& planning_problem) {
  Trajectory tr;
  tr.source = path.string();
  const std::string xml = read_input_file(tr.source, "a CommonRoad solution");
  pugi::xml_document doc;
  if (!doc.load_buffer(xml.data(), xml.size()))
    throw InputError(tr.source, "", "", "malformed XML (a CommonRoad solution was expected)");
  const pugi::xml_node root = doc.child("CommonRoadSolution");
  if (!root) throw InputError(tr.source, "", "", "is not a CommonRoad solution (no <CommonRoadSolution> root)");
  const auto [trajectory, state_name] = trajectory_of(root, tr.source, planning_problem);
  const bool point_mass = std::strcmp(state_name, "pmState") == 0, multi_body = std::strcmp(state_name, "mbState") == 0;
  const std::string base = std::string(trajectory.name()) +
                           "[planningProblem=" + trajectory.attribute("planningProblem").value() + "]/" + state_name;
  int index = 0;
  for (const pugi::xml_node st : trajectory.children(state_name)) {
    const std::string element = base + "[" + std::to_string(index) + "]";
    tr.lines.push_back(index++);
    tr.x.push_back(number(st, "x", tr.source, element)), tr.y.push_back(number(st, "y", tr.source, element));
    const double step = number(st, "time", tr.source, element);
    if (step != std::round(step) || std::abs(step) > 1e9)
      throw InputError(tr.source, element + "/time", number_text(step), "must be a whole time step");
    tr.t.push_back(step * time_step);
    if (point_mass) {
      const double vx = number(st, "xVelocity", tr.source, element), vy = number(st, "yVelocity", tr.source, element);
      tr.v.push_back(std::hypot(vx, vy)), tr.heading.push_back(std::atan2(vy, vx));
    } else {
      const double lateral = multi_body ? number(st, "yVelocity", tr.source, element) : 0.0;
      const double velocity = number(st, "velocity", tr.source, element);
      if (velocity < 0.0)
        throw InputError(tr.source, element + "/velocity", number_text(velocity),
                         "is negative: the trajectory reverses, which calmride's car does not drive");
      tr.v.push_back(std::hypot(velocity, lateral));
      tr.heading.push_back(number(st, "orientation", tr.source, element));
    }
  }
  tr.speeds_given = true;
  tr.element = base;
  tr.benchmark_id = root.attribute("benchmark_id").value();
  tr.planning_problem = trajectory.attribute("planningProblem").value();
  check_trajectory(tr);
  return tr;
}

Trajectory read_trajectory(const std::filesystem::path& path, std::optional<double> time_step,
                           const std::optional<std::string>& planning_problem) {
  if (xml_root_element(path.string()) != "CommonRoadSolution") return read_trajectory_csv(path);
  if (!time_step)
    throw InputError(path.string(), "--time-step", "",
                     "a CommonRoad solution counts time in steps: give --time-step, or a CommonRoad --scenario");
  if (!(*time_step > 0.0 && *time_step <= 10.0))
    throw InputError(path.string(), "--time-step", number_text(*time_step), "expected a time step within (0, 10] s");
  return read_commonroad_solution(path, *time_step, planning_problem);
}

}  // namespace calmride::drives
