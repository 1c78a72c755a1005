#include "calmride/render/run_data.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/sickness.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/scenarios/polyline.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::render {
namespace {

void accumulate(TimeSeries& s) {
  s.d_ms.assign(s.t.size(), 0.0);
  for (std::size_t k = 1; k < s.t.size(); ++k)
    s.d_ms[k] = s.d_ms[k - 1] + (s.ax_w[k] * s.ax_w[k] + s.ay_w[k] * s.ay_w[k]) * (s.t[k] - s.t[k - 1]);
}

void predict(TimeSeries& s, const planner::VehicleMotion& motion) {
  planner::SicknessTrace trace = planner::predict_sickness(motion, {});
  s.msi_t = std::move(trace.t), s.msi = std::move(trace.msi);
}

using core::lerp;
using core::lerp_angle;

// The world a trajectory was judged in, for drawing: its lanes, road users (times from the
// plan's start), goal outlines; the planned footprint and first collision from feasibility.json.
WorldDrawing world_drawing(const planner::Plan& plan, const output::RunDirectory& files) {
  WorldDrawing d;
  const std::optional<scenarios::World> w = scenarios::load_world(scenarios::parse_scenario_ref(plan.world_source));
  if (!w) return d;
  for (const scenarios::RoadLane& l : w->lanes) {
    scenarios::LaneStrip strip;
    strip.type = "driving";
    for (std::size_t i = 0; i < l.left.size(); ++i)
      strip.left.emplace_back(l.left[i].x(), l.left[i].y(), 0.0),
          strip.right.emplace_back(l.right[i].x(), l.right[i].y(), 0.0);
    d.lanes.push_back(std::move(strip));
  }
  for (const scenarios::RoadUser& u : w->users) {
    scenarios::MovingBox box;
    box.label = "road user " + u.id;
    const double reach = scenarios::reach(u.shapes);
    const bool rectangle = u.shapes.size() == 1 && u.shapes.front().vertices.size() == 4 && !u.shapes.front().circle();
    box.length = rectangle ? (u.shapes.front().vertices[0] - u.shapes.front().vertices[1]).norm() : 2.0 * reach;
    box.width = rectangle ? (u.shapes.front().vertices[1] - u.shapes.front().vertices[2]).norm() : 2.0 * reach;
    for (const scenarios::MovingBox::State& st : u.states)
      box.states.push_back({st.t - plan.world_t0, st.x, st.y, st.heading});
    if (!u.dynamic) box.states.resize(1);  // always there
    d.users.push_back(std::move(box));
  }
  for (const scenarios::GoalState& g : w->goal) {
    for (const scenarios::Shape& s : g.shapes) d.goal.push_back(scenarios::outline_points(s));
    for (const std::string& id : g.lanelets)
      if (const scenarios::RoadLane* l = w->find_lane(id)) d.goal.push_back(l->outline.vertices);
  }
  if (!std::filesystem::exists(files.feasibility_json())) return d;
  const nlohmann::json f = read_json_file(files.feasibility_json().string());
  if (!f.contains("road_users")) return d;
  const nlohmann::json& users = f["road_users"];
  if (users["planned"].contains("footprint_m")) {
    const nlohmann::json& box = users["planned"]["footprint_m"];
    d.planned_box = {box.at("length").get<double>(), box.at("width").get<double>(),
                     box.at("centre_ahead").get<double>()};
  }
  for (const char* who : {"planned", "achieved"})
    if (users[who].is_object() && users[who]["collision"].is_object()) {
      const double t = users[who]["collision"]["t"].get<double>() - plan.world_t0;
      d.first_collision = std::min(d.first_collision.value_or(t), t);
    }
  return d;
}

}  // namespace

double RunData::duration() const { return log ? log->rows.back().t : plan.rows.back().t; }

RunData load_run(const std::filesystem::path& dir) {
  RunData run;
  run.name = std::filesystem::absolute(dir).lexically_normal().filename().string();
  if (run.name.empty()) run.name = std::filesystem::absolute(dir).parent_path().filename().string();
  const output::RunDirectory files(dir);
  run.plan = files.read_plan();
  if (!run.plan.scenario_source.empty()) run.route.emplace(scenarios::load_scenario(run.plan.scenario_source));
  if (files.tracked()) run.log = files.read_log();
  run.vehicle = files.read_vehicle().value_or(vehicle::VehicleParams{});
  run.horizons = files.read_plans();
  if (!run.plan.world_source.empty()) run.world = world_drawing(run.plan, files);

  // Planned series: segment k's values at the time it starts (the row's own time).
  for (const planner::PlanRow& r : run.plan.rows) {
    run.planned.t.push_back(r.t);
    run.planned.v.push_back(r.v);
    run.planned.ax.push_back(r.ax);
    run.planned.ay.push_back(r.ay);
    run.planned.ax_w.push_back(r.ax_w);
    run.planned.ay_w.push_back(r.ay_w);
    run.planned.offset.push_back(r.offset);
  }
  accumulate(run.planned);
  predict(run.planned, planner::planned_motion(run.plan));

  if (run.log) {
    const planner::ComfortMetrics m = planner::evaluate_comfort(tracking::achieved_series(*run.log), {});
    std::optional<scenarios::Polyline> centre;
    if (run.route) centre.emplace(scenarios::centre_line(*run.route));
    std::size_t hint = 0;
    for (std::size_t k = 0; k < run.log->rows.size(); ++k) {
      const tracking::LogRow& r = run.log->rows[k];
      run.achieved.t.push_back(r.t);
      run.achieved.v.push_back(r.v);
      run.achieved.ax.push_back(r.ax);
      run.achieved.ay.push_back(r.ay);
      run.achieved.ax_w.push_back(k == 0 ? 0.0 : m.ax_w[k - 1]);
      run.achieved.ay_w.push_back(k == 0 ? 0.0 : m.ay_w[k - 1]);
      run.achieved.lat_error.push_back(r.lat_error);
      run.achieved.friction_use.push_back(r.friction_use);
      if (centre) {
        const scenarios::PathErrors e = centre->errors_near({r.x, r.y}, r.heading, hint, 10, 40);
        hint = e.segment;
        run.achieved.offset.push_back(e.lateral);
      }
    }
    accumulate(run.achieved);
    if (run.log->rows.size() > 1) predict(run.achieved, tracking::achieved_motion(*run.log));
  }
  return run;
}

VehiclePose RunData::pose_at(double t) const {
  VehiclePose p;
  if (log) {
    const auto& rows = log->rows;
    const core::Bracket k = core::bracket(rows, t, [](const tracking::LogRow& r) { return r.t; });
    const tracking::LogRow &a = rows[k.lower], &b = rows[k.upper];
    const double u = k.fraction;
    p.position = {lerp(a.x, b.x, u), lerp(a.y, b.y, u), lerp(a.z, b.z, u)};
    p.heading = lerp_angle(a.heading, b.heading, u);
    p.roll = lerp(a.roll, b.roll, u), p.pitch = lerp(a.pitch, b.pitch, u);
    p.speed = lerp(a.v, b.v, u), p.lat_error = lerp(a.lat_error, b.lat_error, u);
    p.has_wheels = a.wheels[0].orientation.norm() > 0.5;
    for (std::size_t i = 0; i < 4 && p.has_wheels; ++i) {
      p.wheel_position[i] = a.wheels[i].position + u * (b.wheels[i].position - a.wheels[i].position);
      p.wheel_orientation[i] = a.wheels[i].orientation.slerp(u, b.wheels[i].orientation);
    }
    return p;
  }
  const auto& rows = plan.rows;
  const core::Bracket k = core::bracket(rows, t, [](const planner::PlanRow& r) { return r.t; });
  const planner::PlanRow &a = rows[k.lower], &b = rows[k.upper];
  const double u = k.fraction;
  const double road = route ? route->surface_at(lerp(a.s, b.s, u), lerp(a.offset, b.offset, u)).z : 0.0;
  p.position = {lerp(a.x, b.x, u), lerp(a.y, b.y, u), road + vehicle.cog_height};
  p.heading = a.heading;
  p.speed = lerp(a.v, b.v, u);
  return p;
}

VehiclePose RunData::planned_at(double t) const {
  const auto& rows = plan.rows;
  const core::Bracket k = core::bracket(rows, t, [](const planner::PlanRow& r) { return r.t; });
  const planner::PlanRow &a = rows[k.lower], &b = rows[k.upper];
  VehiclePose p;
  p.position = {lerp(a.x, b.x, k.fraction), lerp(a.y, b.y, k.fraction), 0.0};
  p.heading = lerp_angle(a.heading, b.heading, k.fraction);
  p.speed = lerp(a.v, b.v, k.fraction);
  return p;
}

const planner::Plan* RunData::horizon_at(double t) const {
  const auto later = std::upper_bound(horizons.begin(), horizons.end(), t,
                                      [](double time, const planner::Plan& p) { return time < p.rows.front().t; });
  return later == horizons.begin() ? nullptr : &*std::prev(later);
}

}  // namespace calmride::render
