#pragma once
// Human drives (no simulation in here): GPS + IMU logs (docs/DRIVES.md), their reconstruction with two
// linear Kalman filters as in the paper's Section IV, comfort metrics of the
// reconstructed motion, and synthetic logs made from a simulated drive.
#include "calmride/core/csv.hpp"
#include "calmride/core/fields.hpp"
#include "calmride/planner/comfort.hpp"
#include "calmride/scenarios/route.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace calmride::drives {

struct DriveLog {
  struct GpsFix {
    double t = 0, x = 0, y = 0;  // s; m in the route's local east-north frame
    double speed = 0;            // m/s (used only to initialise the velocity)
    bool valid = false;
  };
  struct ImuSample {
    double t = 0, ax = 0, ay = 0;  // s; m/s^2 in the vehicle frame (x forward, y left)
    double yaw = 0;                // rad, from imu_yaw or integrated from imu_yaw_rate
  };
  std::vector<GpsFix> gps;
  std::vector<ImuSample> imu;
  std::string source;  // the file, for messages
};

// Reads the CSV log. Latitude/longitude need the scenario's geo_origin (the
// route start's coordinates). InputError (file, row, column, value) on bad input.
DriveLog read_drive_log(const std::filesystem::path& path, const scenarios::Route& route);

struct KalmanSettings {
  double accel_noise = 0.1;              // m/s^2, std of the IMU input (process noise)
  double gps_noise = 1.0;                // m, std of a GPS fix
  double interpolated_gps_noise = 10.0;  // m, std given to fixes filled in across an outage
  double initial_position_noise = 1.0;   // m
  double initial_velocity_noise = 0.5;   // m/s
  double derivative_window = 0.2;        // s, central difference of the fused velocity for accelerations
};
template <class Self, class Visitor, core::FieldsOf<Self, KalmanSettings> = 0>
void visit_fields(Self& k, Visitor&& v) {
  using core::Rule;
  v("accel_noise", k.accel_noise, Rule::positive);
  v("gps_noise", k.gps_noise, Rule::positive);
  v("interpolated_gps_noise", k.interpolated_gps_noise, Rule::positive);
  v("initial_position_noise", k.initial_position_noise, Rule::positive);
  v("initial_velocity_noise", k.initial_velocity_noise, Rule::positive);
  v("derivative_window", k.derivative_window, Rule::positive);
}
void validate(const KalmanSettings& settings, const std::string& source);

struct Reconstruction {
  std::vector<double> t, x, y, vx, vy, heading, ax, ay, along;  // at the IMU rate; ax, ay in the vehicle frame
  std::vector<double> dead_reckoning_x, dead_reckoning_y;       // IMU integration alone, for comparison
  int outages = 0, filled_fixes = 0;
  double t_start = 0, t_end = 0;    // when the car passes the route's start and end
  planner::ComfortMetrics metrics;  // between t_start and t_end, tail included
  // Predicted sickness (IN1, default seat) after the drive and after 30 laps of it, %.
  double msi_drive = 0.0, msi_30_laps = 0.0;
};

Reconstruction reconstruct(const DriveLog& log, const scenarios::Route& route, const KalmanSettings& settings = {},
                           const planner::ComfortSettings& comfort = {});

core::CsvTable reconstruction_table(const Reconstruction& r);
// summary.json of `calmride evaluate` (without the planners' comparison).
nlohmann::json summary_json(const Reconstruction& r, const std::string& scenario, const std::string& log);
// Travel time, outages and comfort, for people.
std::string brief_report(const Reconstruction& r, const std::string& scenario);

struct SynthOptions {
  double gps_rate = 10.0, imu_rate = 100.0;         // Hz
  double gps_noise = 0.5;                           // m, std per axis
  double gps_speed_noise = 0.1;                     // m/s
  double imu_noise = 0.05;                          // m/s^2, std per axis
  double imu_bias = 0.02;                           // m/s^2, constant, both axes
  double yaw_noise = 0.002;                         // rad
  std::optional<std::pair<double, double>> outage;  // s, fixes invalid in [t0, t1]
  unsigned seed = 1;
};
void validate(const SynthOptions& options, const std::string& source);

// The true motion a synthetic log is made from (a simulated drive), time-ordered.
struct TruthSample {
  double t = 0, x = 0, y = 0, heading = 0, v = 0;  // s, m, rad, m/s
  double ax = 0, ay = 0;                           // m/s^2, vehicle frame
};
// A log in the documented CSV format from a simulated drive (local x/y columns).
// `source` names the truth in messages.
std::string synth_log_csv(const std::vector<TruthSample>& truth, const SynthOptions& options,
                          const std::string& source);

}  // namespace calmride::drives
