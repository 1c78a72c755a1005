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

DriveLog read_drive_log(const std::filesystem::path& path, const scenarios::Route& route) {
  const std::string file = path.string();
  const core::NumericCsv csv = core::read_numeric_csv(path, {"t", "gps_speed", "gps_valid", "imu_ax", "imu_ay"}, true);
  auto has = [&](const char* name) { return csv.find(name).has_value(); };
  const bool local = has("gps_x") && has("gps_y");
  const bool geo = has("gps_lat") && has("gps_lon");
  if (!local && !geo) throw InputError(file, "column gps_x", "", "needs gps_x and gps_y, or gps_lat and gps_lon");
  const bool has_yaw = has("imu_yaw"), has_rate = has("imu_yaw_rate");
  if (!has_yaw && !has_rate) throw InputError(file, "column imu_yaw", "", "needs imu_yaw or imu_yaw_rate");
  const scenarios::Scenario& sc = route.scenario();
  if (geo && !local && !sc.geo_origin)
    throw InputError(file, "column gps_lat", "",
                     "latitude/longitude need the scenario's geo_origin (" + sc.source + ")");

  DriveLog log;
  log.source = file;
  double last_t = -std::numeric_limits<double>::infinity();
  std::optional<double> yaw;  // integrated from the rate when no angle column
  double yaw_t = 0.0;
  const auto c_t = csv.find("t"), c_valid = csv.find("gps_valid"), c_speed = csv.find("gps_speed"),
             c_x = csv.find("gps_x"), c_y = csv.find("gps_y"), c_lat = csv.find("gps_lat"), c_lon = csv.find("gps_lon"),
             c_ax = csv.find("imu_ax"), c_ay = csv.find("imu_ay"), c_yaw = csv.find("imu_yaw"),
             c_rate = csv.find("imu_yaw_rate");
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
          if (!x || !y)
            throw InputError(file, "row " + std::to_string(row) + ", column gps_x", "", "a valid fix needs a position");
          fix.x = *x, fix.y = *y;
        } else {
          const auto lat = get(c_lat), lon = get(c_lon);
          if (!lat || !lon)
            throw InputError(file, "row " + std::to_string(row) + ", column gps_lat", "",
                             "a valid fix needs a position");
          // Local east-north frame around the route start (equirectangular; metres-accurate over kilometres).
          fix.x = sc.start.x +
                  kEarthRadius * std::cos(sc.geo_origin->lat_deg * kDeg) * (*lon - sc.geo_origin->lon_deg) * kDeg;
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
        if (!angle)
          throw InputError(file, "row " + std::to_string(row) + ", column imu_yaw", "",
                           "an IMU row needs its yaw angle");
        s.yaw = *angle;
      } else {
        const auto rate = get(c_rate);
        if (!rate)
          throw InputError(file, "row " + std::to_string(row) + ", column imu_yaw_rate", "",
                           "an IMU row needs its yaw rate");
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

}  // namespace calmride::drives
