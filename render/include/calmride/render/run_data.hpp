#pragma once
// A run directory as the renderer sees it: the plan, the achieved log when the
// plan was tracked, the route, and the time series the plots draw.
#include "calmride/planner/plan.hpp"
#include "calmride/scenarios/route.hpp"
#include "calmride/scenarios/world_check.hpp"
#include "calmride/tracking/closed_loop.hpp"
#include "calmride/vehicle/vehicle_params.hpp"

#include <Eigen/Geometry>

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace calmride::render {

struct TimeSeries {
  std::vector<double> t, v, ax, ay, ax_w, ay_w, offset;  // SI; offset from the lane centre, + left
  std::vector<double> lat_error, friction_use;           // achieved only
  std::vector<double> d_ms;                              // accumulated (without the tail), m^2/s^3
  std::vector<double> msi_t, msi;                        // s, %: predicted sickness over the drive (IN1, default seat)
};

struct VehiclePose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // centre of mass, m
  double heading = 0.0, roll = 0.0, pitch = 0.0;       // rad
  double speed = 0.0, lat_error = 0.0;
  bool has_wheels = false;
  std::array<Eigen::Vector3d, 4> wheel_position;
  std::array<Eigen::Quaterniond, 4> wheel_orientation;
};

// A trajectory judged in a scenario's world (plan.world_source): what the scene adds.
struct WorldDrawing {
  std::vector<scenarios::LaneStrip> lanes;         // every lane of the road
  std::vector<scenarios::MovingBox> users;         // the road users, times from the plan's start
  std::vector<std::vector<Eigen::Vector2d>> goal;  // outlines of the goal region (shapes, lanelets)
  scenarios::Footprint planned_box;                // the planned footprint (feasibility.json)
  std::optional<double> first_collision;           // s from the plan's start: planned or by the car, the earlier
};

struct RunData {
  std::string name;
  planner::Plan plan;
  std::optional<tracking::SimLog> log;
  std::optional<scenarios::Route> route;
  vehicle::VehicleParams vehicle;       // the car that was driven (defaults for untracked runs)
  TimeSeries planned, achieved;         // achieved empty without a log
  std::vector<planner::Plan> horizons;  // a drive's every plan (plans/, --keep-plans), absolute times; else empty
  std::optional<WorldDrawing> world;

  double duration() const;
  // The car at time t: from the achieved log (interpolated) or, without one, from the plan.
  VehiclePose pose_at(double t) const;
  // The planned state at time t: position (z 0), heading, speed.
  VehiclePose planned_at(double t) const;
  // The plan the car followed at time t (the last started by then); null without horizons.
  const planner::Plan* horizon_at(double t) const;
};

// Reads run directory DIR (plan; closed loop and vehicle when tracked) and
// reloads the route. InputError on a missing or bad run directory.
RunData load_run(const std::filesystem::path& dir);

}  // namespace calmride::render
