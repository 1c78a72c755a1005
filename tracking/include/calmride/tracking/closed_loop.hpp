#pragma once
// Closed-loop simulation: a tracking controller drives the Bullet vehicle along
// a Plan (a spatio-temporal reference sampled at time t), logging the achieved
// motion at a fixed rate.
#include "calmride/planner/plan.hpp"
#include "calmride/vehicle/vehicle.hpp"

#include <array>
#include <string>
#include <vector>

namespace calmride::tracking {

enum class Controller { stanley, pure_pursuit, lqr };
Controller parse_controller(const std::string& text, const std::string& source);  // "stanley" | "pure-pursuit" | "lqr", else InputError
const char* to_string(Controller controller);

// Gains of every controller (JSON file with these sections and keys; all optional).
struct Gains {
  struct {
    double lookahead_time = 0.5;  // s, lookahead = max(min_lookahead, lookahead_time * v)
    double min_lookahead = 3.0;   // m
  } pure_pursuit;
  struct {
    double gain = 2.5;       // 1/s, cross-track gain k in atan(k e / (v + softening))
    double softening = 1.0;  // m/s
  } stanley;
  struct {
    double q_lateral = 1.0;  // 1/m^2
    double q_heading = 1.0;  // 1/rad^2
    double r_steer = 4.0;    // 1/rad^2
  } lqr;
  struct {
    double kp = 1.0;  // 1/s on the speed error
    double ki = 0.2;  // 1/s^2 on its integral
    double ks = 0.5;  // 1/s^2 on the along-track (time) error, keeps the car on schedule
  } longitudinal;
  bool understeer_feedforward = true;  // add K v^2 kappa to the steering feedforward (tire model)
  double control_dt = 0.01;            // s
};
Gains read_gains(const std::string& path);
void validate(const Gains& gains, const std::string& source);

struct SimOptions {
  double physics_dt = 1e-3;      // s
  double log_dt = 0.01;          // s (100 Hz)
  double max_path_error = 3.0;   // m: farther from the planned path counts as leaving the road
  double max_heading_error = 1.2;  // rad: beyond, the car has spun
  double max_roll = 0.8;         // rad: beyond, it has flipped
  double stall_time = 3.0;       // s below 0.5 m/s while the plan moves
  double initial_offset = 0.0;   // m, start displaced left of the plan's first waypoint (controller tests)
};
void validate(const SimOptions& options, const std::string& source);

struct LogRow {
  double t = 0, x = 0, y = 0, z = 0, heading = 0, roll = 0, pitch = 0, v = 0, ax = 0, ay = 0, yaw_rate = 0;
  double steer = 0, drive_force = 0, brake_force = 0;
  double lat_error = 0, heading_error = 0, speed_error = 0, along_error = 0;
  double friction_use = 0;  // the largest of the four wheels
  double steer_command = 0, drive_command = 0, brake_command = 0;
  std::array<vehicle::WheelState, 4> wheels;
};

struct SimLog {
  std::vector<LogRow> rows;
  bool completed = false;
  std::string stop_reason;  // "completed", or why the run stopped early
  double stop_time = 0.0;
  double wall_time_s = 0.0;
};

SimLog simulate(const planner::Plan& plan, const vehicle::VehicleParams& params, vehicle::Model model,
                Controller controller, const Gains& gains, const SimOptions& options = {});

// The achieved accelerations as a series: step k runs from row k-1 to row k
// with that interval's mean accelerations (the log's ax, ay at row k).
planner::AccelerationSeries achieved_series(const SimLog& log);

}  // namespace calmride::tracking
