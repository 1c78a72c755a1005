#include "calmride/drives/drive_log.hpp"

#include "calmride/core/constants.hpp"
#include "calmride/core/csv.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/scenarios/polyline.hpp"

#include <algorithm>
#include <cmath>

namespace calmride::drives {
namespace {

constexpr double kEarthRadius = 6371000.0;  // m
constexpr double kDeg = core::kDegree;

}  // namespace

namespace {

// The log's columns and how one row becomes a GPS fix and an IMU sample.
struct LogRows {
  LogRows(const core::NumericCsv& c, const std::string& f, const scenarios::Scenario& s, bool xy, bool angle)
      : csv(c), file(f), sc(s), local(xy), has_yaw(angle) {}
  const core::NumericCsv& csv;
  const std::string& file;
  const scenarios::Scenario& sc;
  bool local = false, has_yaw = false;  // gps_x/gps_y (else lat/lon); imu_yaw (else the rate)
  std::optional<std::size_t> t = csv.find("t"), valid = csv.find("gps_valid"), speed = csv.find("gps_speed"),
                             x = csv.find("gps_x"), y = csv.find("gps_y"), lat = csv.find("gps_lat"),
                             lon = csv.find("gps_lon"), ax = csv.find("imu_ax"), ay = csv.find("imu_ay"),
                             yaw = csv.find("imu_yaw"), rate = csv.find("imu_yaw_rate");
  std::optional<double> yaw_so_far;  // integrated from the rate when no angle column
  double yaw_t = 0.0;

  std::optional<double> get(std::size_t i,
                            const std::optional<std::size_t>& c) const {  // empty cells are absent values
    if (!c || std::isnan(csv.rows[i][*c])) return std::nullopt;
    return csv.rows[i][*c];
  }
  InputError error(std::size_t i, const char* column, const std::string& value, const std::string& problem) const {
    return InputError(file, "row " + std::to_string(csv.lines[i]) + ", column " + column, value, problem);
  }
  DriveLog::GpsFix fix(std::size_t i, double t_s, double valid_flag) const {
    DriveLog::GpsFix f;
    f.t = t_s;
    f.valid = valid_flag != 0.0;
    f.speed = get(i, speed).value_or(0.0);
    if (!f.valid) return f;
    if (local) {
      const auto px = get(i, x), py = get(i, y);
      if (!px || !py) throw error(i, "gps_x", "", "a valid fix needs a position");
      f.x = *px, f.y = *py;
      return f;
    }
    const auto la = get(i, lat), lo = get(i, lon);
    if (!la || !lo) throw error(i, "gps_lat", "", "a valid fix needs a position");
    // Local east-north frame around the route start (equirectangular; metres-accurate over kilometres).
    f.x = sc.start.x + kEarthRadius * std::cos(sc.geo_origin->lat_deg * kDeg) * (*lo - sc.geo_origin->lon_deg) * kDeg;
    f.y = sc.start.y + kEarthRadius * (*la - sc.geo_origin->lat_deg) * kDeg;
    return f;
  }
  DriveLog::ImuSample imu(std::size_t i, double t_s, double a_x, double a_y) {
    DriveLog::ImuSample s;
    s.t = t_s, s.ax = a_x, s.ay = a_y;
    if (has_yaw) {
      const auto angle = get(i, yaw);
      if (!angle) throw error(i, "imu_yaw", "", "an IMU row needs its yaw angle");
      s.yaw = *angle;
      return s;
    }
    const auto r = get(i, rate);
    if (!r) throw error(i, "imu_yaw_rate", "", "an IMU row needs its yaw rate");
    if (!yaw_so_far) yaw_so_far = 0.0, yaw_t = t_s;  // set from the first GPS course in reconstruct()
    *yaw_so_far += *r * (t_s - yaw_t);
    yaw_t = t_s;
    s.yaw = *yaw_so_far;
    return s;
  }
};

}  // namespace

DriveLog read_drive_log(const std::filesystem::path& path, const scenarios::Route& route) {
  const std::string file = path.string();
  const core::NumericCsv csv = core::read_numeric_csv(path, {"t", "gps_speed", "gps_valid", "imu_ax", "imu_ay"}, true);
  auto has = [&](const char* name) { return csv.find(name).has_value(); };
  const bool local = has("gps_x") && has("gps_y");
  const bool geo = has("gps_lat") && has("gps_lon");
  if (!local && !geo) throw InputError(file, "column gps_x", "", "needs gps_x and gps_y, or gps_lat and gps_lon");
  if (!has("imu_yaw") && !has("imu_yaw_rate"))
    throw InputError(file, "column imu_yaw", "", "needs imu_yaw or imu_yaw_rate");
  const scenarios::Scenario& sc = route.scenario();
  if (geo && !local && !sc.geo_origin)
    throw InputError(file, "column gps_lat", "",
                     "latitude/longitude need the scenario's geo_origin (" + sc.source + ")");

  DriveLog log;
  log.source = file;
  LogRows rows(csv, file, sc, local, has("imu_yaw"));
  double last_t = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const std::optional<double> t = rows.get(i, rows.t);
    if (!t) throw rows.error(i, "t", "", "every row needs a time");
    if (!(*t > last_t))
      throw rows.error(i, "t", number_text(*t),
                       *t == last_t ? "duplicate time" : "times must increase (previous " + number_text(last_t) + ")");
    last_t = *t;
    if (const auto valid = rows.get(i, rows.valid)) log.gps.push_back(rows.fix(i, *t, *valid));
    const auto ax = rows.get(i, rows.ax), ay = rows.get(i, rows.ay);
    if (ax && ay) log.imu.push_back(rows.imu(i, *t, *ax, *ay));
  }
  if (log.imu.size() < 2) throw InputError(file, "", "", "the log has fewer than two IMU samples");
  if (std::none_of(log.gps.begin(), log.gps.end(), [](const DriveLog::GpsFix& f) { return f.valid; }))
    throw InputError(file, "column gps_valid", "", "the log has no valid GPS fix");
  return log;
}

}  // namespace calmride::drives
