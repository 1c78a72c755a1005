// Human-drive reconstruction: the Kalman filter against analytic cases, a
// synthetic log of a known drive reconstructed within stated bounds (with and
// without a 15 s GPS outage), and bad logs.
#include "calmride/planner/integral.hpp"
#include "calmride/core/constants.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/tracking/closed_loop.hpp"
#include "calmride/drives/drive_log.hpp"
#include "kalman.hpp"

#include "scratch.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace calmride;
using namespace calmride::tracking;
using namespace calmride::drives;
using calmride::drives::internal::Kalman1D;
namespace fs = std::filesystem;

namespace {

// A known drive: a12-exit's lane centre at 6-9 m/s, driven by the closed loop (~120 s).
const SimLog& known_drive() {
  static const SimLog log = [] {
    const scenarios::Route route(scenarios::load_scenario("a12-exit"));
    const planner::Plan plan = test::centre_plan(route, [](double s) { return 7.5 + 1.5 * std::sin(s / 25.0); });
    return simulate(plan, vehicle::VehicleParams{}, vehicle::Model::tire, Controller::stanley, Gains{});
  }();
  return log;
}

std::vector<TruthSample> truth_samples(const SimLog& log) {
  std::vector<TruthSample> truth;
  for (const LogRow& r : log.rows) truth.push_back({r.t, r.x, r.y, r.heading, r.v, r.ax, r.ay});
  return truth;
}

planner::ComfortMetrics truth_metrics(const SimLog& log) { return planner::evaluate_comfort(achieved_series(log), {}); }

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = test::scratch_dir() / (name + ".csv");
  std::ofstream(p) << text;
  return p;
}

}  // namespace

TEST(Kalman1D, PredictionIsExactKinematicsAndCovarianceGrowsAsDerived) {
  Kalman1D f(2.0, 3.0, 0.5, 0.2);
  f.predict(1.5, 2.0, 0.0);
  EXPECT_NEAR(f.position(), 2.0 + 3.0 * 2.0 + 0.5 * 1.5 * 4.0, 1e-12);
  EXPECT_NEAR(f.velocity(), 3.0 + 1.5 * 2.0, 1e-12);
  // P = F P0 F^T: [[0.5 + 4 * 0.2, 2 * 0.2], [2 * 0.2, 0.2]].
  EXPECT_NEAR(f.covariance(0, 0), 1.3, 1e-12);
  EXPECT_NEAR(f.covariance(0, 1), 0.4, 1e-12);
  EXPECT_NEAR(f.covariance(1, 1), 0.2, 1e-12);
  // Scalar update: gain P00 / (P00 + R), posterior variance P00 R / (P00 + R).
  Kalman1D g(0.0, 1.0, 4.0, 1.0);
  g.update(2.0, 1.0);
  EXPECT_NEAR(g.position(), 0.0 + 4.0 / 5.0 * 2.0, 1e-12);
  EXPECT_NEAR(g.covariance(0, 0), 4.0 * 1.0 / 5.0, 1e-12);
  EXPECT_NEAR(g.velocity(), 1.0, 1e-12);  // no position-velocity correlation yet
  // Repeated exact measurements of a static point converge on it.
  Kalman1D h(10.0, 0.0, 100.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    h.predict(0.0, 0.1, 1e-4);
    h.update(3.0, 0.25);
  }
  EXPECT_NEAR(h.position(), 3.0, 1e-3);
  EXPECT_NEAR(h.velocity(), 0.0, 1e-2);
}

TEST(DriveReconstruction, SyntheticLogOfAKnownDriveWithAndWithoutAnOutage) {
  const scenarios::Route route(scenarios::load_scenario("a12-exit"));
  const SimLog& truth = known_drive();
  ASSERT_TRUE(truth.completed()) << truth.stop_text();
  const planner::ComfortMetrics expected = truth_metrics(truth);
  for (bool outage : {false, true}) {
    SynthOptions o;
    if (outage) o.outage = std::make_pair(22.0, 37.0);  // 15 s, through the first roundabout and the turns after it
    const fs::path file = write(outage ? "outage" : "clean", synth_log_csv(truth_samples(truth), o, "known drive"));
    const Reconstruction r = reconstruct(read_drive_log(file, route), route);
    EXPECT_NEAR(r.metrics.d_ma, expected.d_ma, 0.10 * expected.d_ma) << "outage " << outage;
    EXPECT_NEAR(r.metrics.d_ms, expected.d_ms, 0.10 * expected.d_ms) << "outage " << outage;
    EXPECT_NEAR(r.t_end - r.t_start, truth.rows.back().t, 0.2);
    double squared = 0.0;
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      const LogRow& row =
          truth.rows[std::min(truth.rows.size() - 1, static_cast<std::size_t>(std::lround(r.t[i] / 0.01)))];
      squared += std::pow(r.x[i] - row.x, 2) + std::pow(r.y[i] - row.y, 2);
    }
    const double rms = std::sqrt(squared / static_cast<double>(r.t.size()));
    EXPECT_LT(rms, outage ? 3.0 : 1.0) << "position RMS error, outage " << outage;  // bounds stated in docs/DRIVES.md
    EXPECT_EQ(r.outages, outage ? 1 : 0);
  }
}

TEST(DriveLogs, LatitudeLongitudeAreProjectedAroundTheRouteOrigin) {
  const scenarios::Route route(scenarios::load_scenario("a12-exit"));
  const auto& geo = *route.scenario().geo_origin;
  const double dlat = 100.0 / 6371000.0 * 180.0 / calmride::core::kPi;  // 100 m north
  const std::string text =
      "t,gps_lat,gps_lon,gps_speed,gps_valid,imu_ax,imu_ay,imu_yaw\n"
      "0," +
      std::to_string(geo.lat_deg) + "," + std::to_string(geo.lon_deg) +
      ",10,1,0,0,0\n"
      "0.1," +
      std::to_string(geo.lat_deg + dlat) + "," + std::to_string(geo.lon_deg) + ",10,1,0,0,0\n";
  const DriveLog log = read_drive_log(write("geo", text), route);
  ASSERT_EQ(log.gps.size(), 2u);
  EXPECT_NEAR(log.gps[0].x, route.scenario().start.x, 0.01);
  EXPECT_NEAR(log.gps[1].y - log.gps[0].y, 100.0, 0.05);
  EXPECT_NEAR(log.gps[1].x - log.gps[0].x, 0.0, 1e-6);
}

TEST(DriveLogs, BadLogsGiveClearErrors) {
  const scenarios::Route route(scenarios::load_scenario("s-bend"));
  auto error_of = [&](const std::string& name, const std::string& text) {
    try {
      reconstruct(read_drive_log(write(name, text), route), route);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string header = "t,gps_x,gps_y,gps_speed,gps_valid,imu_ax,imu_ay,imu_yaw\n";
  EXPECT_NE(error_of("unsorted", header + "0,0,0,10,1,0,0,0\n0.2,2,0,10,1,0,0,0\n0.1,1,0,10,1,0,0,0\n")
                .find("times must increase"),
            std::string::npos);
  EXPECT_NE(error_of("duplicate", header + "0,0,0,10,1,0,0,0\n0,0,0,10,1,0,0,0\n").find("duplicate time"),
            std::string::npos);
  EXPECT_NE(error_of("columns", "t,gps_x,gps_y,imu_ax\n0,0,0,0\n").find("gps_speed"), std::string::npos);
  EXPECT_NE(error_of("nan", header + "0,0,0,10,1,0,0,0\n0.1,nan,0,10,1,0,0,0\n").find("row 3, column gps_x"),
            std::string::npos);
  EXPECT_NE(error_of("start", header + "0,,,10,0,0,0,0\n0.1,1,0,10,1,0,0,0\n0.2,2,0,10,1,0,0,0\n")
                .find("starts in a GPS outage"),
            std::string::npos);
  EXPECT_NE(
      error_of("end", header + "0,0,0,10,1,0,0,0\n0.1,1,0,10,1,0,0,0\n0.2,,,10,0,0,0,0\n").find("ends in a GPS outage"),
      std::string::npos);
  // A drive that stops 100 m short of the route's end.
  std::string short_drive = header;
  for (int i = 0; i <= 50; ++i)
    short_drive += std::to_string(i * 0.1) + "," + std::to_string(i * 1.0) + ",0,10,1,0,0,0\n";
  EXPECT_NE(error_of("short", short_drive).find("before the route's end"), std::string::npos);
}
