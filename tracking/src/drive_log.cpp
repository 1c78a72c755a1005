#include "calmride/tracking/drive_log.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/csv.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/tracking/path_error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <random>

namespace calmride::tracking {
namespace {

constexpr double kEarthRadius = 6371000.0;  // m
constexpr double kDeg = core::kDegree;

}  // namespace

DriveLog read_drive_log(const std::filesystem::path& path, const scenarios::Route& route) {
  const std::string file = path.string();
  if (!std::filesystem::exists(path)) throw InputError(file, "", "", "cannot open the log for reading");
  const core::NumericCsv csv = core::read_numeric_csv(path, {"t", "gps_speed", "gps_valid", "imu_ax", "imu_ay"}, true);
  auto has = [&](const char* name) { return csv.find(name).has_value(); };
  const bool local = has("gps_x") && has("gps_y");
  const bool geo = has("gps_lat") && has("gps_lon");
  if (!local && !geo) throw InputError(file, "column gps_x", "", "needs gps_x and gps_y, or gps_lat and gps_lon");
  const bool has_yaw = has("imu_yaw"), has_rate = has("imu_yaw_rate");
  if (!has_yaw && !has_rate) throw InputError(file, "column imu_yaw", "", "needs imu_yaw or imu_yaw_rate");
  const scenarios::Scenario& sc = route.scenario();
  if (geo && !local && !sc.geo_origin)
    throw InputError(file, "column gps_lat", "", "latitude/longitude need the scenario's geo_origin (" + sc.source + ")");

  DriveLog log;
  double last_t = -std::numeric_limits<double>::infinity();
  std::optional<double> yaw;  // integrated from the rate when no angle column
  double yaw_t = 0.0;
  const auto c_t = csv.find("t"), c_valid = csv.find("gps_valid"), c_speed = csv.find("gps_speed"), c_x = csv.find("gps_x"),
             c_y = csv.find("gps_y"), c_lat = csv.find("gps_lat"), c_lon = csv.find("gps_lon"), c_ax = csv.find("imu_ax"),
             c_ay = csv.find("imu_ay"), c_yaw = csv.find("imu_yaw"), c_rate = csv.find("imu_yaw_rate");
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const int row = csv.lines[i];
    auto get = [&](const std::optional<std::size_t>& c) -> std::optional<double> {  // empty cells are absent values
      if (!c || std::isnan(csv.rows[i][*c])) return std::nullopt;
      return csv.rows[i][*c];
    };
    const std::optional<double> t = get(c_t);
    if (!t) throw InputError(file, "row " + std::to_string(row) + ", column t", "", "every row needs a time");
    if (!(*t > last_t))
      throw InputError(file, "row " + std::to_string(row) + ", column t", number_text(*t),
                       *t == last_t ? "duplicate time" : "times must increase (previous " + number_text(last_t) + ")");
    last_t = *t;
    if (const auto valid = get(c_valid)) {
      DriveLog::GpsFix fix;
      fix.t = *t;
      fix.valid = *valid != 0.0;
      fix.speed = get(c_speed).value_or(0.0);
      if (fix.valid) {
        if (local) {
          const auto x = get(c_x), y = get(c_y);
          if (!x || !y) throw InputError(file, "row " + std::to_string(row) + ", column gps_x", "", "a valid fix needs a position");
          fix.x = *x, fix.y = *y;
        } else {
          const auto lat = get(c_lat), lon = get(c_lon);
          if (!lat || !lon) throw InputError(file, "row " + std::to_string(row) + ", column gps_lat", "", "a valid fix needs a position");
          // Local east-north frame around the route start (equirectangular; metres-accurate over kilometres).
          fix.x = sc.start.x + kEarthRadius * std::cos(sc.geo_origin->lat_deg * kDeg) * (*lon - sc.geo_origin->lon_deg) * kDeg;
          fix.y = sc.start.y + kEarthRadius * (*lat - sc.geo_origin->lat_deg) * kDeg;
        }
      }
      log.gps.push_back(fix);
    }
    const auto ax = get(c_ax), ay = get(c_ay);
    if (ax && ay) {
      DriveLog::ImuSample s;
      s.t = *t, s.ax = *ax, s.ay = *ay;
      if (has_yaw) {
        const auto angle = get(c_yaw);
        if (!angle) throw InputError(file, "row " + std::to_string(row) + ", column imu_yaw", "", "an IMU row needs its yaw angle");
        s.yaw = *angle;
      } else {
        const auto rate = get(c_rate);
        if (!rate) throw InputError(file, "row " + std::to_string(row) + ", column imu_yaw_rate", "", "an IMU row needs its yaw rate");
        if (!yaw) yaw = 0.0, yaw_t = *t;  // set from the first GPS course in reconstruct()
        *yaw += *rate * (*t - yaw_t);
        yaw_t = *t;
        s.yaw = *yaw;
      }
      log.imu.push_back(s);
    }
  }
  if (log.imu.size() < 2) throw InputError(file, "", "", "the log has fewer than two IMU samples");
  if (std::none_of(log.gps.begin(), log.gps.end(), [](const DriveLog::GpsFix& f) { return f.valid; }))
    throw InputError(file, "column gps_valid", "", "the log has no valid GPS fix");
  return log;
}

void validate(const KalmanSettings& k, const std::string& source) {
  const std::pair<const char*, double> fields[] = {{"accel_noise", k.accel_noise}, {"gps_noise", k.gps_noise},
                                                   {"interpolated_gps_noise", k.interpolated_gps_noise},
                                                   {"initial_position_noise", k.initial_position_noise},
                                                   {"initial_velocity_noise", k.initial_velocity_noise},
                                                   {"derivative_window", k.derivative_window}};
  for (const auto& [name, v] : fields)
    if (!(v > 0.0) || !std::isfinite(v)) throw InputError(source, name, number_text(v), "must be a positive number");
}

Kalman1D::Kalman1D(double position, double velocity, double position_var, double velocity_var) : x_{position, velocity} {
  p_[0][0] = position_var, p_[0][1] = p_[1][0] = 0.0, p_[1][1] = velocity_var;
}

void Kalman1D::predict(double a, double dt, double q) {
  // x' = F x + G a with F = [[1, dt], [0, 1]], G = [dt^2/2, dt]; P' = F P F^T + G G^T q.
  x_[0] += x_[1] * dt + 0.5 * a * dt * dt;
  x_[1] += a * dt;
  const double p00 = p_[0][0] + dt * (p_[1][0] + p_[0][1]) + dt * dt * p_[1][1];
  const double p01 = p_[0][1] + dt * p_[1][1];
  const double p11 = p_[1][1];
  const double g0 = 0.5 * dt * dt, g1 = dt;
  p_[0][0] = p00 + g0 * g0 * q;
  p_[0][1] = p_[1][0] = p01 + g0 * g1 * q;
  p_[1][1] = p11 + g1 * g1 * q;
}

void Kalman1D::update(double z, double r) {
  const double s = p_[0][0] + r;
  const double k0 = p_[0][0] / s, k1 = p_[1][0] / s;
  const double innovation = z - x_[0];
  x_[0] += k0 * innovation;
  x_[1] += k1 * innovation;
  const double p00 = (1.0 - k0) * p_[0][0], p01 = (1.0 - k0) * p_[0][1], p11 = p_[1][1] - k1 * p_[0][1];
  p_[0][0] = p00, p_[0][1] = p_[1][0] = p01, p_[1][1] = p11;
}

Reconstruction reconstruct(const DriveLog& raw, const scenarios::Route& route, const KalmanSettings& k,
                           const planner::ComfortSettings& comfort) {
  validate(k, "kalman settings");
  DriveLog log = raw;
  Reconstruction r;
  // Fill outages by linear interpolation between the last and the first valid fix.
  std::vector<bool> filled(log.gps.size(), false);
  for (std::size_t i = 0; i < log.gps.size();) {
    if (log.gps[i].valid) { ++i; continue; }
    std::size_t j = i;
    while (j < log.gps.size() && !log.gps[j].valid) ++j;
    if (i == 0) throw InputError("log", "gps_valid", "0", "the log starts in a GPS outage: no fix before it to interpolate from");
    if (j == log.gps.size()) throw InputError("log", "gps_valid", "0", "the log ends in a GPS outage: no fix after it to interpolate to");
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

  // Yaw from a rate integrates from zero; align it with the first fix's course when the log has no angle.
  const DriveLog::GpsFix& first = log.gps.front();
  const auto first_imu = std::lower_bound(log.imu.begin(), log.imu.end(), first.t, [](const DriveLog::ImuSample& s, double t) { return s.t < t; });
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
  const std::size_t n = r.t.size();
  if (n < 3) throw InputError("log", "t", "", "too few IMU samples after the first GPS fix");

  // Accelerations of the fused motion: central differences of its velocity, in the vehicle frame.
  r.ax.assign(n, 0.0), r.ay.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t lo = i, hi = i;
    while (lo > 0 && r.t[i] - r.t[lo - 1] <= k.derivative_window / 2.0) --lo;
    while (hi + 1 < n && r.t[hi + 1] - r.t[i] <= k.derivative_window / 2.0) ++hi;
    if (hi == lo) continue;
    const double dt = r.t[hi] - r.t[lo];
    const double awx_i = (r.vx[hi] - r.vx[lo]) / dt, awy_i = (r.vy[hi] - r.vy[lo]) / dt;
    const double c = std::cos(r.heading[i]), sn = std::sin(r.heading[i]);
    r.ax[i] = awx_i * c + awy_i * sn;
    r.ay[i] = -awx_i * sn + awy_i * c;
  }

  // Where the car passes the route's start and end.
  const Polyline line = centre_line(route);
  std::size_t hint = 0;
  r.along.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const PathErrors e = i == 0 ? line.errors({r.x[i], r.y[i]}, r.heading[i]) : line.errors_near({r.x[i], r.y[i]}, r.heading[i], hint, 10, 60);
    hint = e.segment;
    r.along[i] = e.along;
  }
  const double tolerance = 5.0;  // m: a log may start or end this close to the route's ends
  if (r.along.front() > tolerance)
    throw InputError("log", "t", number_text(r.t.front()),
                     "the drive starts " + number_text(r.along.front()) + " m into the route; the log must cover its start");
  const auto end_it = std::find_if(r.along.begin(), r.along.end(), [&](double s) { return s >= route.length() - 0.05; });
  const double max_along = *std::max_element(r.along.begin(), r.along.end());
  if (end_it == r.along.end() && max_along < route.length() - tolerance)
    throw InputError("log", "t", number_text(r.t.back()),
                     "the drive ends " + number_text(route.length() - max_along) + " m before the route's end; the log must cover it");
  const std::size_t i_end = end_it == r.along.end() ? n - 1 : static_cast<std::size_t>(end_it - r.along.begin());
  std::size_t i_start = 0;
  while (i_start + 1 < i_end && r.along[i_start + 1] <= 0.0) ++i_start;
  r.t_start = r.t[i_start], r.t_end = r.t[i_end];

  planner::AccelerationSeries series;
  for (std::size_t i = i_start + 1; i <= i_end; ++i) {
    series.dt.push_back(r.t[i] - r.t[i - 1]);
    series.ax.push_back(r.ax[i]);
    series.ay.push_back(r.ay[i]);
  }
  r.metrics = planner::evaluate_comfort(series, comfort);
  return r;
}

core::CsvTable reconstruction_table(const Reconstruction& r) {
  core::CsvTable t({"t", "x", "y", "vx", "vy", "speed", "heading", "ax", "ay", "along", "dead_reckoning_x", "dead_reckoning_y"});
  for (std::size_t i = 0; i < r.t.size(); ++i)
    t.add_row({r.t[i], r.x[i], r.y[i], r.vx[i], r.vy[i], std::hypot(r.vx[i], r.vy[i]), r.heading[i], r.ax[i], r.ay[i], r.along[i],
               r.dead_reckoning_x[i], r.dead_reckoning_y[i]});
  return t;
}

std::string synth_log_csv(const SimLog& truth, const SynthOptions& o) {
  if (truth.rows.size() < 2) throw InputError("run", "achieved.csv", "", "needs at least two samples");
  if (!(o.gps_rate > 0.0) || !(o.imu_rate > 0.0) || o.gps_rate > o.imu_rate)
    throw InputError("command line", "--gps-rate", number_text(o.gps_rate), "rates must be positive with gps_rate <= imu_rate");
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  const auto& rows = truth.rows;
  auto sample = [&](double t) {  // the truth at t by linear interpolation
    const core::Bracket k = core::bracket(rows, t, [](const LogRow& r) { return r.t; });
    const LogRow &a = rows[k.lower], &b = rows[k.upper];
    const double u = k.fraction;
    LogRow r = a;
    r.x = core::lerp(a.x, b.x, u), r.y = core::lerp(a.y, b.y, u), r.v = core::lerp(a.v, b.v, u);
    r.ax = core::lerp(a.ax, b.ax, u), r.ay = core::lerp(a.ay, b.ay, u);
    r.heading = core::lerp_angle(a.heading, b.heading, u);
    return r;
  };
  std::string out = "t,gps_x,gps_y,gps_speed,gps_valid,imu_ax,imu_ay,imu_yaw\n";
  const double t0 = rows.front().t, t1 = rows.back().t;
  const long imu_n = static_cast<long>(std::floor((t1 - t0) * o.imu_rate + 1e-9));
  const long every = std::max(1L, std::lround(o.imu_rate / o.gps_rate));
  for (long i = 0; i <= imu_n; ++i) {
    const double t = t0 + static_cast<double>(i) / o.imu_rate;
    const LogRow s = sample(t);
    std::string line = core::format_number(t) + ",";
    if (i % every == 0) {
      const bool valid = !(o.outage && t >= o.outage->first && t <= o.outage->second);
      if (valid)
        line += core::format_number(s.x + o.gps_noise * unit(rng)) + "," + core::format_number(s.y + o.gps_noise * unit(rng)) + ",";
      else
        line += ",,";
      line += core::format_number(std::max(0.0, s.v + o.gps_speed_noise * unit(rng))) + "," + (valid ? "1" : "0") + ",";
    } else {
      line += ",,,,";
    }
    line += core::format_number(s.ax + o.imu_bias + o.imu_noise * unit(rng)) + "," +
            core::format_number(s.ay + o.imu_bias + o.imu_noise * unit(rng)) + "," +
            core::format_number(s.heading + o.yaw_noise * unit(rng)) + "\n";
    out += line;
  }
  return out;
}

}  // namespace calmride::tracking
