#include "calmride/drives/drive_log.hpp"
#include "calmride/planner/sickness.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "calmride/scenarios/polyline.hpp"
#include "kalman.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::drives {
using internal::Kalman1D;

void validate(const KalmanSettings& k, const std::string& source) { core::validate_fields(k, source); }

namespace {

std::string source_of(const DriveLog& log) { return log.source.empty() ? "drive log" : log.source; }

// Fills outages by linear interpolation between the last fix before and the
// first after; returns which fixes were filled.
std::vector<bool> fill_outages(DriveLog& log, Reconstruction& r) {
  std::vector<bool> filled(log.gps.size(), false);
  for (std::size_t i = 0; i < log.gps.size();) {
    if (log.gps[i].valid) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < log.gps.size() && !log.gps[j].valid) ++j;
    if (i == 0)
      throw InputError(source_of(log), "gps_valid", "0",
                       "the log starts in a GPS outage: no fix before it to interpolate from");
    if (j == log.gps.size())
      throw InputError(source_of(log), "gps_valid", "0",
                       "the log ends in a GPS outage: no fix after it to interpolate to");
    const DriveLog::GpsFix &a = log.gps[i - 1], &b = log.gps[j];
    for (std::size_t m = i; m < j; ++m) {
      const double u = (log.gps[m].t - a.t) / (b.t - a.t);
      log.gps[m].x = a.x + u * (b.x - a.x), log.gps[m].y = a.y + u * (b.y - a.y);
      filled[m] = true;
      ++r.filled_fixes;
    }
    ++r.outages;
    i = j;
  }
  return filled;
}

// Two Kalman filters (east, north) driven by the IMU in the world frame,
// corrected by the fixes; IMU-only dead reckoning beside them.
void fuse(const DriveLog& log, const std::vector<bool>& filled, const KalmanSettings& k, Reconstruction& r) {
  const DriveLog::GpsFix& first = log.gps.front();
  const auto first_imu = std::lower_bound(log.imu.begin(), log.imu.end(), first.t,
                                          [](const DriveLog::ImuSample& s, double t) { return s.t < t; });
  const DriveLog::ImuSample& start_imu = first_imu == log.imu.end() ? log.imu.back() : *first_imu;
  const double yaw0 = start_imu.yaw;
  Kalman1D fx(first.x, first.speed * std::cos(yaw0), k.initial_position_noise * k.initial_position_noise,
              k.initial_velocity_noise * k.initial_velocity_noise);
  Kalman1D fy(first.y, first.speed * std::sin(yaw0), k.initial_position_noise * k.initial_position_noise,
              k.initial_velocity_noise * k.initial_velocity_noise);
  double dr_x = first.x, dr_y = first.y, dr_vx = fx.velocity(), dr_vy = fy.velocity();
  const double q = k.accel_noise * k.accel_noise;

  // Events in time order: IMU samples set the input (held until the next), fixes correct.
  std::size_t g = 1;  // the first fix initialised the filters
  double t = first.t, awx = 0.0, awy = 0.0;
  auto advance = [&](double to) {
    const double dt = to - t;
    if (dt <= 0.0) return;
    fx.predict(awx, dt, q);
    fy.predict(awy, dt, q);
    dr_x += dr_vx * dt + 0.5 * awx * dt * dt, dr_vx += awx * dt;
    dr_y += dr_vy * dt + 0.5 * awy * dt * dt, dr_vy += awy * dt;
    t = to;
  };
  for (const DriveLog::ImuSample& s : log.imu) {
    if (s.t < first.t) continue;
    while (g < log.gps.size() && log.gps[g].t <= s.t) {
      advance(log.gps[g].t);
      const double sd = filled[g] ? k.interpolated_gps_noise : k.gps_noise;
      fx.update(log.gps[g].x, sd * sd);
      fy.update(log.gps[g].y, sd * sd);
      ++g;
    }
    advance(s.t);
    const double yaw = s.yaw;
    awx = s.ax * std::cos(yaw) - s.ay * std::sin(yaw);
    awy = s.ax * std::sin(yaw) + s.ay * std::cos(yaw);
    r.t.push_back(s.t);
    r.x.push_back(fx.position()), r.y.push_back(fy.position());
    r.vx.push_back(fx.velocity()), r.vy.push_back(fy.velocity());
    r.heading.push_back(yaw);
    r.dead_reckoning_x.push_back(dr_x), r.dead_reckoning_y.push_back(dr_y);
  }
}

// Accelerations of the fused motion: central differences of its velocity over
// `window` seconds, in the vehicle frame.
void differentiate_velocity(double window, Reconstruction& r) {
  const std::size_t n = r.t.size();
  r.ax.assign(n, 0.0), r.ay.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t lo = i, hi = i;
    while (lo > 0 && r.t[i] - r.t[lo - 1] <= window / 2.0) --lo;
    while (hi + 1 < n && r.t[hi + 1] - r.t[i] <= window / 2.0) ++hi;
    if (hi == lo) continue;
    const double dt = r.t[hi] - r.t[lo];
    const double awx_i = (r.vx[hi] - r.vx[lo]) / dt, awy_i = (r.vy[hi] - r.vy[lo]) / dt;
    const double c = std::cos(r.heading[i]), sn = std::sin(r.heading[i]);
    r.ax[i] = awx_i * c + awy_i * sn;
    r.ay[i] = -awx_i * sn + awy_i * c;
  }
}

// Samples where the car passes the route's start and end (r.along filled).
std::pair<std::size_t, std::size_t> route_passage(const scenarios::Route& route, const std::string& source,
                                                  Reconstruction& r) {
  const std::size_t n = r.t.size();
  const scenarios::Polyline line = scenarios::centre_line(route);
  std::size_t hint = 0;
  r.along.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const scenarios::PathErrors e = i == 0 ? line.errors({r.x[i], r.y[i]}, r.heading[i])
                                           : line.errors_near({r.x[i], r.y[i]}, r.heading[i], hint, 10, 60);
    hint = e.segment;
    r.along[i] = e.along;
  }
  const double tolerance = 5.0;  // m: a log may start or end this close to the route's ends
  if (r.along.front() > tolerance)
    throw InputError(
        source, "t", number_text(r.t.front()),
        "the drive starts " + number_text(r.along.front()) + " m into the route; the log must cover its start");
  const auto end_it =
      std::find_if(r.along.begin(), r.along.end(), [&](double s) { return s >= route.length() - 0.05; });
  const double max_along = *std::max_element(r.along.begin(), r.along.end());
  if (end_it == r.along.end() && max_along < route.length() - tolerance)
    throw InputError(source, "t", number_text(r.t.back()),
                     "the drive ends " + number_text(route.length() - max_along) +
                         " m before the route's end; the log must cover it");
  const std::size_t i_end = end_it == r.along.end() ? n - 1 : static_cast<std::size_t>(end_it - r.along.begin());
  std::size_t i_start = 0;
  while (i_start + 1 < i_end && r.along[i_start + 1] <= 0.0) ++i_start;
  return {i_start, i_end};
}

}  // namespace

Reconstruction reconstruct(const DriveLog& raw, const scenarios::Route& route, const KalmanSettings& k,
                           const planner::ComfortSettings& comfort) {
  validate(k, "kalman settings");
  DriveLog log = raw;
  Reconstruction r;
  const std::vector<bool> filled = fill_outages(log, r);
  fuse(log, filled, k, r);
  if (r.t.size() < 3) throw InputError(source_of(log), "t", "", "too few IMU samples after the first GPS fix");
  differentiate_velocity(k.derivative_window, r);
  const auto [i_start, i_end] = route_passage(route, source_of(log), r);
  r.t_start = r.t[i_start], r.t_end = r.t[i_end];

  planner::AccelerationSeries series;
  for (std::size_t i = i_start + 1; i <= i_end; ++i) {
    series.dt.push_back(r.t[i] - r.t[i - 1]);
    series.ax.push_back(r.ax[i]);
    series.ay.push_back(r.ay[i]);
  }
  r.metrics = planner::evaluate_comfort(series, comfort);
  auto drive = [&](const std::vector<double>& v) {
    return std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(i_start),
                               v.begin() + static_cast<std::ptrdiff_t>(i_end) + 1);
  };
  const planner::VehicleMotion motion = planner::planar_motion(drive(r.t), drive(r.heading), drive(r.ax), drive(r.ay));
  r.msi_drive = planner::final_msi(motion, {}, 1);
  r.msi_30_laps = planner::final_msi(motion, {}, 30);
  return r;
}

nlohmann::json summary_json(const Reconstruction& r, const std::string& scenario, const std::string& log) {
  nlohmann::json j = {
      {"scenario", scenario},
      {"log", log},
      {"travel_time_s", r.t_end - r.t_start},
      {"t_start_s", r.t_start},
      {"t_end_s", r.t_end},
      {"gps_outages", r.outages},
      {"filled_fixes", r.filled_fixes},
      {"sickness", {{"model", "in1"}, {"msi_drive_pct", r.msi_drive}, {"msi_30_laps_pct", r.msi_30_laps}}}};
  j.update(planner::metrics_json(r.metrics));
  return j;
}

std::string brief_report(const Reconstruction& r, const std::string& scenario) {
  const planner::ComfortMetrics& m = r.metrics;
  return "drive         " + scenario + ": travel time " + core::fixed(r.t_end - r.t_start, 2) + " s, " +
         std::to_string(r.outages) + " GPS outage(s), " + std::to_string(r.filled_fixes) + " fixes interpolated\n" +
         "comfort       D_MS " + core::fixed(m.d_ms, 2) + ", D_MA " + core::fixed(m.d_ma, 2) + " m^2/s^3, MSDV " +
         core::fixed(m.msdv, 3) + ", ISO Wf " + core::fixed(m.msdv_iso_wf, 3) + " m/s^1.5; peaks ax " +
         core::fixed(m.peak_ax, 2) + ", ay " + core::fixed(m.peak_ay, 2) + " m/s^2\n" +
         "sickness      MSI (in1) after the drive " + core::fixed(r.msi_drive, 3) + " %, after 30 laps " +
         core::fixed(r.msi_30_laps, 2) + " %\n";
}

core::CsvTable reconstruction_table(const Reconstruction& r) {
  core::CsvTable t(
      {"t", "x", "y", "vx", "vy", "speed", "heading", "ax", "ay", "along", "dead_reckoning_x", "dead_reckoning_y"});
  for (std::size_t i = 0; i < r.t.size(); ++i)
    t.add_row({r.t[i], r.x[i], r.y[i], r.vx[i], r.vy[i], std::hypot(r.vx[i], r.vy[i]), r.heading[i], r.ax[i], r.ay[i],
               r.along[i], r.dead_reckoning_x[i], r.dead_reckoning_y[i]});
  return t;
}

}  // namespace calmride::drives
