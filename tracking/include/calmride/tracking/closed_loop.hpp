#pragma once
// Closed-loop simulation: a tracking controller drives the Bullet vehicle along
// a Plan (a spatio-temporal reference sampled at time t), logging the achieved
// motion at a fixed rate.
#include "calmride/planner/plan.hpp"
#include "calmride/tracking/controllers.hpp"
#include "calmride/tracking/disturbances.hpp"
#include "calmride/tracking/gains.hpp"
#include "calmride/vehicle/vehicle.hpp"

#include "calmride/planner/sickness.hpp"

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace calmride::tracking {

struct SimOptions {
  double physics_dt = 1e-3;        // s
  double log_dt = 0.01;            // s (100 Hz)
  double max_path_error = 3.0;     // m: farther from the planned path counts as leaving the road
  double max_heading_error = 1.2;  // rad: beyond, the car has spun
  double max_roll = 0.8;           // rad: beyond, it has flipped
  double stall_time = 3.0;         // s below 0.5 m/s while the plan moves
  double initial_offset = 0.0;     // m, start displaced left of the plan's first waypoint (controller tests)
  std::shared_ptr<const scenarios::RoadSurface> surface;  // the road's 3D surface (grade, bank); null: flat
  std::shared_ptr<const RoadConditions> conditions;  // friction patches, wind gusts; null: none (each loop copies it)
};
void validate(const SimOptions& options, const std::string& source);

struct LogRow {
  double t = 0, x = 0, y = 0, z = 0, heading = 0, roll = 0, pitch = 0, v = 0, ax = 0, ay = 0, yaw_rate = 0;
  double az = 0;  // m/s^2, vertical (world z), gravity-free, mean over the log interval
  // m/s^2, chassis frame (x forward, y left, z up), gravity included: what an
  // accelerometer on the body reads, mean over the log interval.
  Eigen::Vector3d specific_force = Eigen::Vector3d::Zero();
  double steer = 0, drive_force = 0, brake_force = 0;
  double lat_error = 0, heading_error = 0, speed_error = 0, along_error = 0;
  double friction_use = 0;  // the largest of the four wheels
  double steer_command = 0, drive_command = 0, brake_command = 0;
  std::array<vehicle::WheelState, 4> wheels;
};

// Why a closed-loop run ended.
// diverged: the simulation produced a non-finite state (absurd parameters or gains).
enum class StopReason { completed, left_road, spun, flipped, stalled, diverged, read_from_file };

struct SimLog {
  std::vector<LogRow> rows;
  StopReason stop_reason = StopReason::completed;
  std::string stop_detail;  // the measured value that stopped it (or the directory read from)
  double stop_time = 0.0;
  double wall_time_s = 0.0;
  std::optional<ControllerStatistics> controller;  // the lateral controller's solves (MPC), when it optimises
  std::string stop_text() const;                   // e.g. "completed", "left the road (3.1 m from the path)"
  // Ran to the plan's end; a log read back from a run directory is taken as whole.
  bool completed() const { return stop_reason == StopReason::completed || stop_reason == StopReason::read_from_file; }
};

// The closed loop step by step, for plans that change while the car drives
// (a planner in the loop): the car, the controllers and the log persist, the
// reference is replaced. Starts on `plan`'s first waypoint, following it.
class ClosedLoop {
 public:
  ClosedLoop(const planner::Plan& plan, const vehicle::VehicleParams& params, vehicle::Model model,
             Controller controller, const Gains& gains, const SimOptions& options = {});
  ~ClosedLoop();
  ClosedLoop(const ClosedLoop&) = delete;
  ClosedLoop& operator=(const ClosedLoop&) = delete;

  // Follows `plan` (absolute times) from now on; `last`: it ends where the run
  // does, so reaching its end completes the run (otherwise a later plan must come).
  void follow(const planner::Plan& plan, bool last);
  // Simulates until time t (s) or a stop rule; false once stopped.
  bool run_until(double t);
  const vehicle::State& state() const;
  bool stopped() const;
  const SimLog& log() const;
  SimLog finish();  // the log, with the wall time spent in run_until; the loop is spent

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One plan followed to its end (or a stop rule).
SimLog simulate(const planner::Plan& plan, const vehicle::VehicleParams& params, vehicle::Model model,
                Controller controller, const Gains& gains, const SimOptions& options = {});

// The achieved accelerations as a series: step k runs from row k-1 to row k
// with that interval's mean accelerations (the log's ax, ay at row k).
planner::AccelerationSeries achieved_series(const SimLog& log);
// The logged 6-DOF motion at the centre of mass, for the sickness model.
planner::VehicleMotion achieved_motion(const SimLog& log);

}  // namespace calmride::tracking
