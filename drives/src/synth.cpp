#include "calmride/drives/drive_log.hpp"

#include "calmride/core/csv.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/json_fields.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace calmride::drives {

void validate(const SynthOptions& o, const std::string& source) {
  if (!(o.gps_rate > 0.0) || !(o.imu_rate > 0.0) || o.gps_rate > o.imu_rate || o.imu_rate > 10000.0)
    throw InputError(source, "gps_rate", number_text(o.gps_rate),
                     "rates must be positive with gps_rate <= imu_rate <= 10000 Hz");
  // Sensors, however poor, measure a car: beyond these a log is noise (inf made a log of +-inf).
  const struct {
    const char* field;
    double value, low, high;
    const char* unit;
  } limits[] = {{"gps_noise", o.gps_noise, 0.0, 1000.0, "m"},
                {"gps_speed_noise", o.gps_speed_noise, 0.0, 100.0, "m/s"},
                {"imu_noise", o.imu_noise, 0.0, 100.0, "m/s^2"},
                {"imu_bias", o.imu_bias, -100.0, 100.0, "m/s^2"},
                {"yaw_noise", o.yaw_noise, 0.0, 3.15, "rad"}};
  for (const auto& l : limits)
    if (!(l.value >= l.low && l.value <= l.high))
      throw InputError(source, l.field, number_text(l.value),
                       "expected a value within [" + number_text(l.low) + ", " + number_text(l.high) + "] " + l.unit);
  if (o.outage && !(o.outage->second > o.outage->first))
    throw InputError(source, "outage", number_text(o.outage->first) + ":" + number_text(o.outage->second),
                     "needs T0 < T1");
}

std::string synth_log_csv(const std::vector<TruthSample>& rows, const SynthOptions& o, const std::string& source) {
  if (rows.size() < 2) throw InputError(source, "", "", "the truth needs at least two samples");
  validate(o, "synthetic log options");
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  auto sample = [&](double t) {  // the truth at t by linear interpolation
    const core::Bracket k = core::bracket(rows, t, [](const TruthSample& r) { return r.t; });
    const TruthSample &a = rows[k.lower], &b = rows[k.upper];
    const double u = k.fraction;
    TruthSample r = a;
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
    const TruthSample s = sample(t);
    std::string line = core::format_number(t) + ",";
    if (i % every == 0) {
      const bool valid = !(o.outage && t >= o.outage->first && t <= o.outage->second);
      if (valid)
        line += core::format_number(s.x + o.gps_noise * unit(rng)) + "," +
                core::format_number(s.y + o.gps_noise * unit(rng)) + ",";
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

}  // namespace calmride::drives
