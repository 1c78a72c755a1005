// Planners in other processes (calmride drive --planner-cmd, docs/PROTOCOL.md):
// the two example planners drive whole routes; every way a planner can fail
// (malformed or wrong answers, late ones, a crash, flooding, never starting)
// is recorded or stops the drive with a clear message, and none hangs.
#include "calmride/core/input_error.hpp"
#include "calmride/output/run_directory.hpp"
#include "planner_protocol.hpp"
#include "run_service.hpp"

#include "scratch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <thread>
#include <algorithm>
#include <fstream>
#include <sstream>

using namespace calmride;

namespace {

const std::string kExamples = std::string(CALMRIDE_SOURCE_DIR) + "/examples/planners/";
const std::string kMisbehaving =
    "/usr/bin/python3 " + std::string(CALMRIDE_SOURCE_DIR) + "/tests/planners/misbehaving.py";

app::DriveSpec external(const std::string& scenario, const std::string& command) {
  app::DriveSpec spec;
  spec.plan.scenario = scenarios::parse_scenario_ref(scenario);
  spec.planner_cmd = command;
  spec.deadline_ms = 1e9;  // no wall-clock deadline unless a test is about one
  return spec;
}

using calmride::test::slurp;

int count_status(const app::DriveResult& r, const std::string& status) {
  int n = 0;
  for (const planner::ReplanRecord& p : r.replans) n += p.status == status;
  return n;
}

// The message of the PlanningFailure `spec` ends in ("" when it completes).
std::string failure_of(const app::DriveSpec& spec) {
  try {
    app::drive(spec);
  } catch (const app::PlanningFailure& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// Station form: the lane centre at a curvature-limited speed (2 m/s^2 lateral).
TEST(ExternalPlanner, StationFormKeepsTheLaneCentreAtItsCurvatureLimitedSpeed) {
  const app::DriveResult r = app::drive(external("roundabout", "/usr/bin/python3 " + kExamples + "lane_centre.py"));
  const scenarios::Route route(scenarios::load_scenario("roundabout"));
  ASSERT_TRUE(r.tracked.log.completed()) << r.tracked.log.stop_text();
  EXPECT_TRUE(r.tracked.report.feasible);
  EXPECT_EQ(r.tracked.report.lane_departure_time, 0.0);
  EXPECT_EQ(count_status(r, "ok"), static_cast<int>(r.replans.size()));
  EXPECT_NEAR(static_cast<double>(r.replans.size()), r.tracked.log.stop_time / 0.2, 2.0);  // one request every 0.2 s
  double worst_offset = 0.0;
  for (const planner::PlanRow& row : r.executed.rows) {
    worst_offset = std::max(worst_offset, std::abs(row.offset));
    EXPECT_LT(row.v * row.v * std::abs(route.at(row.s).curvature), 2.0 * 1.02) << "s = " << row.s;
  }
  EXPECT_LT(worst_offset, 0.25);  // each plan blends from the car's offset (its tracking error) to the centre
}

// Timed form: world points (t, x, y, v), projected and checked by calmride.
TEST(ExternalPlanner, TimedFormDrivesTheRouteAndIsDeterministic) {
  const app::DriveSpec spec = external("s-bend", "/usr/bin/python3 " + kExamples + "timed_points.py");
  const std::filesystem::path a = test::scratch_dir("a"), b = test::scratch_dir("b");
  app::write_drive(output::RunDirectory(a), app::drive(spec));
  app::write_drive(output::RunDirectory(b), app::drive(spec));
  for (const char* file : {"plan.csv", "achieved.csv", "wheels.csv", "feasibility.json"})
    EXPECT_EQ(slurp(a / file), slurp(b / file)) << file;
  const output::RunDirectory dir(a);
  const planner::Plan executed = dir.read_plan();
  EXPECT_TRUE(dir.tracked());
  EXPECT_NEAR(executed.rows.back().s, scenarios::Route(scenarios::load_scenario("s-bend")).length(),
              1e-6);  // to the route end
  const nlohmann::json summary = nlohmann::json::parse(slurp(a / "summary.json"));
  EXPECT_EQ(summary["drive"]["fallbacks"].get<int>(), 0);
  EXPECT_GT(summary["drive"]["replans"].get<int>(), 50);
}

// Broken and wrong answers: the previous plan goes on, the reason is recorded.
TEST(ExternalPlanner, MalformedAndWrongAnswersAreRecordedAndThePreviousPlanGoesOn) {
  const app::DriveResult r = app::drive(external("s-bend", kMisbehaving + " --malformed 3,9,10 --wrong-schema 5"));
  ASSERT_TRUE(r.tracked.log.completed());
  EXPECT_EQ(count_status(r, "malformed"), 3);
  EXPECT_EQ(count_status(r, "wrong-schema"), 1);
  for (const planner::ReplanRecord& p : r.replans) {
    EXPECT_EQ(p.fallback, p.status != "ok");
    if (p.status == "malformed") {
      EXPECT_NE(p.reason.find("malformed JSON"), std::string::npos) << p.reason;
    }
    if (p.status == "wrong-schema") {
      EXPECT_NE(p.reason.find("stations[1].v"), std::string::npos) << p.reason;
    }
  }
}

// Late answers: not used; when they arrive later they are recognised by their
// seq and discarded, never taken for the answer to a later request.
TEST(ExternalPlanner, LateAnswersMissTheirDeadlineAndAreNotTakenForLaterOnes) {
  app::DriveSpec spec = external("s-bend", kMisbehaving + " --late 5,6 --sleep 0.4");
  spec.deadline_ms = 150.0;
  const app::DriveResult r = app::drive(spec);
  ASSERT_TRUE(r.tracked.log.completed());
  int misses = 0;
  for (const planner::ReplanRecord& p : r.replans) misses += p.deadline_miss;
  EXPECT_GE(misses, 2);
  EXPECT_EQ(count_status(r, "late"), misses);
  EXPECT_EQ(r.replans[5].status, "late");  // the request with seq 6 (seq counts from 1)
  // Every accepted plan starts where its request found the car.
  EXPECT_EQ(count_status(r, "ok") + misses, static_cast<int>(r.replans.size()));
}

// A planner that ends mid-drive: its misses are counted until max_misses, then
// the drive stops with the planner's exit status in the message.
TEST(ExternalPlanner, ACrashStopsTheDriveAfterMaxMisses) {
  app::DriveSpec spec = external("s-bend", kMisbehaving + " --crash-at 20");
  const std::string message = failure_of(spec);
  EXPECT_NE(message.find("10 unusable answers in a row"), std::string::npos) << message;
  EXPECT_NE(message.find("exit code 3"), std::string::npos) << message;
  spec.max_misses = 3;
  EXPECT_NE(failure_of(spec).find("3 unusable answers in a row"), std::string::npos);
}

// Junk without end on the planner's stdout: read at most 1 MiB per request, each a miss.
TEST(ExternalPlanner, AFloodingPlannerIsStoppedNotWaitedFor) {
  const std::string message = failure_of(external("s-bend", kMisbehaving + " --flood-at 4"));
  EXPECT_NE(message.find("unusable answers in a row"), std::string::npos) << message;
  EXPECT_NE(message.find("malformed JSON"), std::string::npos) << message;
}

TEST(ExternalPlanner, APlannerThatNeverStartsIsAnErrorWithinTheTimeout) {
  app::DriveSpec spec = external("s-bend", kMisbehaving + " --never-ready");
  spec.start_timeout_s = 0.5;
  const std::string message = failure_of(spec);
  EXPECT_NE(message.find("did not answer start within 0.5 s"), std::string::npos) << message;
  EXPECT_NE(failure_of(external("s-bend", "/nonexistent/planner")).find("ended before answering start (exit code 127)"),
            std::string::npos);
  EXPECT_NE(failure_of(external("s-bend", "echo '{\"type\": \"hello\"}'")).find("answered start wrongly"),
            std::string::npos);
}

// A planner that slows the car to a crawl (0.06 m/s: valid plans, no stall)
// short of the route end and keeps it there: the drive ends with an error, not never.
TEST(ExternalPlanner, APlannerThatStopsTheCarForGoodEndsTheDrive) {
  const std::string message = failure_of(external("urban-corner", kMisbehaving + " --creep-at 40"));
  EXPECT_NE(message.find("did not bring the car to the route end within"), std::string::npos) << message;
}

// Each thing said once: a planner that says ready and ends before its first plan
// (the exit status was appended twice), and a malformed answer (its prefix was doubled).
TEST(ExternalPlanner, FailuresSayEachThingOnce) {
  const std::filesystem::path dir = test::scratch_dir("say-once");
  std::ofstream(dir / "ready_then_gone.py")
      << "import sys\nsys.stdin.readline()\nprint('{\"type\": \"ready\"}', flush=True)\n";
  const std::string message =
      failure_of(external("s-bend", "/usr/bin/python3 " + (dir / "ready_then_gone.py").string()));
  const auto count = [](const std::string& text, const std::string& part) {
    int n = 0;
    for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count(message, "(exit code 0)"), 1) << message;
  scenarios::Route route{scenarios::load_scenario("s-bend")};
  const std::string bad = app::protocol::parse_answer("{\"type\": ", 1, {}, route, scenarios::centre_line(route)).error;
  EXPECT_EQ(count(bad, "malformed JSON"), 1) << bad;
}

// What a drive keeps of superseded plans is their executed part (plans kept whole grew
// without bound); the executed plan is the same as from the whole plans.
TEST(ExternalPlanner, SupersededPlansKeepOnlyWhatWasExecuted) {
  app::DriveSpec spec = external("roundabout", "/usr/bin/python3 " + kExamples + "timed_points.py");
  const app::DriveResult trimmed = app::drive(spec);
  spec.keep_plans = true;
  const app::DriveResult whole = app::drive(spec);
  ASSERT_EQ(trimmed.executed.rows.size(), whole.executed.rows.size());
  for (std::size_t k = 0; k < whole.executed.rows.size(); ++k) {
    EXPECT_EQ(trimmed.executed.rows[k].offset, whole.executed.rows[k].offset) << k;
    EXPECT_EQ(trimmed.executed.rows[k].v, whole.executed.rows[k].v) << k;
  }
  EXPECT_TRUE(trimmed.plans.empty());
  EXPECT_GT(whole.plans.size(), 10u);
}

// Processes whose command line holds `marker` (a test's unique sleep time).
int processes_with(const std::string& marker) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    std::ifstream in(entry.path() / "cmdline", std::ios::binary);
    std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    if (cmdline.find(marker) != std::string::npos) ++n;
  }
  return n;
}

// Nothing a drive started is left when it ends: not a background child of the
// planner, not one that left its process group (setsid), not a double fork. They
// kept calmride's stderr open, so `calmride ... | tee` waited for them.
TEST(ExternalPlanner, NothingItStartedOutlivesTheDrive) {
  const std::filesystem::path dir = test::scratch_dir("orphans");
  std::ofstream(dir / "orphaner.sh") << "( setsid sleep 317.4321 & )\n"
                                        "( sleep 318.4321 & ) &\n"
                                        "sleep 319.4321 &\n"
                                        "exec /usr/bin/python3 "
                                     << kExamples << "lane_centre.py\n";
  for (const bool fails : {false, true}) {  // the drive ends normally, and as a failure
    app::DriveSpec spec = external("s-bend", "/bin/sh " + (dir / "orphaner.sh").string());
    if (fails) spec.max_misses = 1, spec.plan.source = "test", spec.replan_period = 0.2, spec.deadline_ms = 1e-3;
    try {
      app::drive(spec);
    } catch (const app::PlanningFailure&) {}
    int left = 0;
    for (int wait = 0; wait < 100 && (left = processes_with("4321")) > 0; ++wait)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EXPECT_EQ(left, 0) << (fails ? "after a failed drive" : "after a drive");
  }
}

TEST(ExternalPlanner, AnswersWithoutSeqAreTakenInOrder) {
  const app::DriveResult r = app::drive(external("urban-corner", kMisbehaving + " --no-seq"));
  EXPECT_TRUE(r.tracked.log.completed());
  EXPECT_EQ(count_status(r, "ok"), static_cast<int>(r.replans.size()));
}

// The messages themselves.
class Protocol : public ::testing::Test {
 protected:
  scenarios::Route route{scenarios::load_scenario("s-bend")};
  scenarios::Polyline lane = scenarios::centre_line(route);
  app::protocol::CarState car = [] {
    app::protocol::CarState c;
    c.t = 2.0, c.x = 30.0, c.s = 30.0, c.v = 13.0;
    return c;
  }();
  std::string error_of(const nlohmann::json& answer) {
    return app::protocol::parse_answer(answer.dump(), 4, car, route, lane).error;
  }
};

TEST_F(Protocol, RequestsCoverThePreviewFromTheCarsStation) {
  const nlohmann::json q = app::protocol::plan_request(4, car, route, 8.0, 0.2);
  EXPECT_EQ(q["type"], "plan");
  EXPECT_EQ(q["seq"], 4);
  const nlohmann::json& st = q["stations"];
  EXPECT_LE(st.front()["s"].get<double>(), car.s);
  EXPECT_GT(st.front()["s"].get<double>(), car.s - 5.0);
  double time_ahead = 0.0;
  for (std::size_t k = 1; k < st.size(); ++k)
    time_ahead += (st[k]["s"].get<double>() - st[k - 1]["s"].get<double>()) / st[k - 1]["v_max"].get<double>();
  EXPECT_GE(time_ahead, 8.0);
  EXPECT_LT(time_ahead, 8.5);
  for (const char* key : {"s", "x", "y", "heading", "curvature", "y_min", "y_max", "v_min", "v_max"})
    EXPECT_TRUE(st[0].contains(key)) << key;
  for (const char* key : {"x", "y", "heading", "v", "ax", "ay", "yaw_rate", "s", "offset"})
    EXPECT_TRUE(q["state"].contains(key)) << key;
  // No message carries nan or inf (they are not JSON): refused before anything is sent.
  app::protocol::CarState lost = car;
  lost.ax = std::nan("");
  EXPECT_THROW(app::protocol::plan_request_line(6, lost, route, 8.0, 0.2), std::logic_error);
  // Near the end: to the route end.
  car.s = 200.0;
  EXPECT_NEAR(app::protocol::plan_request(5, car, route, 8.0, 0.2)["stations"].back()["s"].get<double>(),
              route.length(), 1e-9);
  const nlohmann::json start = app::protocol::start_message("s-bend", vehicle::VehicleParams{}, 0.2, 8.0);
  EXPECT_EQ(start["protocol"], 1);
  EXPECT_TRUE(start["vehicle"].contains("mass"));
}

TEST_F(Protocol, StationAnswersAreTimedByCalmridesKinematics) {
  const app::protocol::Answer a = app::protocol::parse_answer(
      R"({"type": "plan", "seq": 4, "stations": [{"s": 30, "offset": 0, "v": 13}, {"s": 43, "offset": 0.1, "v": 13}, {"s": 56, "offset": 0.2, "v": 13}]})",
      4, car, route, lane);
  ASSERT_TRUE(a.plan) << a.error;
  EXPECT_DOUBLE_EQ(a.plan->rows.front().t, 2.0);
  EXPECT_NEAR(a.plan->rows[1].t, 3.0, 1e-3);  // 13 m at 13 m/s (the chord of a 0.1 m offset change)
  EXPECT_NEAR(a.plan->rows[2].offset, 0.2, 1e-12);
}

TEST_F(Protocol, TimedAnswersMustAgreeWithTheirSpeeds) {
  nlohmann::json points = nlohmann::json::array();
  for (int k = 0; k < 5; ++k) points.push_back({{"t", 2.0 + k}, {"x", 30.0 + 13.0 * k}, {"y", 0.0}, {"v", 13.0}});
  EXPECT_EQ(error_of({{"type", "plan"}, {"points", points}}), "");
  points[4]["t"] = 7.0;  // 1 s late for its 13 m at 13 m/s
  EXPECT_NE(error_of({{"type", "plan"}, {"points", points}}).find("points[4].t = 7: disagrees by 0.99"),
            std::string::npos)
      << error_of({{"type", "plan"}, {"points", points}});
}

// Timed answers are anchored to the request: their first point near its time (1000 s
// in the past was an internal error, 1000 s ahead a drive at 10 149 m/s RMS speed
// error) and every point near the route (1e200 m overflowed the search to s = 0).
TEST_F(Protocol, TimedAnswersAreAnchoredToTheRequest) {
  const auto points_from = [](double t0, double x0) {
    nlohmann::json points = nlohmann::json::array();
    for (int k = 0; k < 5; ++k) points.push_back({{"t", t0 + k}, {"x", x0 + 13.0 * k}, {"y", 0.0}, {"v", 13.0}});
    return nlohmann::json{{"type", "plan"}, {"points", points}};
  };
  EXPECT_EQ(error_of(points_from(2.5, 30.0)), "");
  for (double t0 : {-998.0, 1002.0}) {
    const std::string e = error_of(points_from(t0, 30.0));
    EXPECT_EQ(e.rfind("wrong schema: points[0].t = ", 0), 0u) << e;
    EXPECT_NE(e.find("from the request's time 2 s"), std::string::npos) << e;
  }
  const std::string far = error_of(points_from(2.0, 1e200));
  EXPECT_NE(far.find("farther than the route is long"), std::string::npos) << far;
  // A seq of the wrong type is a wrong answer (it read as stale, then as no answer within the deadline).
  const nlohmann::json good = {{"s", 30}, {"offset", 0}, {"v", 13}}, next = {{"s", 40}, {"offset", 0}, {"v", 13}};
  EXPECT_EQ(error_of({{"type", "plan"}, {"seq", "4"}, {"stations", {good, next}}}).rfind("wrong schema: seq", 0), 0u);
}

TEST_F(Protocol, AnAnswerHoldsAtMostTenThousandEntries) {
  nlohmann::json stations = nlohmann::json::array();
  for (int k = 0; k <= 10000; ++k) stations.push_back({{"s", 30.0 + 0.01 * k}, {"offset", 0}, {"v", 13}});
  const std::string e = error_of({{"type", "plan"}, {"stations", stations}});
  EXPECT_NE(e.find("stations = 10001 entries: at most 10000"), std::string::npos) << e;
}

TEST_F(Protocol, BadAnswersNameTheirFault) {
  const nlohmann::json good = {{"s", 30}, {"offset", 0}, {"v", 13}}, next = {{"s", 40}, {"offset", 0}, {"v", 13}};
  EXPECT_EQ(app::protocol::parse_answer("{\"type\": ", 4, car, route, lane).error.rfind("malformed JSON", 0), 0u);
  EXPECT_EQ(error_of({{"type", "plan"}, {"seq", 3}, {"stations", {good, next}}}), "stale");
  EXPECT_NE(error_of({{"type", "plam"}, {"stations", {good, next}}}).find("type = plam"), std::string::npos);
  EXPECT_NE(error_of({{"type", "plan"}}).find("either stations"), std::string::npos);
  EXPECT_NE(error_of({{"type", "plan"}, {"stations", {good}}}).find("at least 2"), std::string::npos);
  EXPECT_NE(error_of({{"type", "plan"}, {"stations", {next, good}}}).find("stations[1].s = 30"), std::string::npos);
  EXPECT_NE(
      error_of({{"type", "plan"}, {"stations", {good, {{"s", 40}, {"offset", 0}, {"v", -1}}}}}).find("stations[1].v"),
      std::string::npos);
  EXPECT_NE(
      error_of({{"type", "plan"}, {"stations", {good, {{"s", 40}, {"offset", 0}, {"v", 13}, {"w", 1}}}}}).find("w"),
      std::string::npos);
  EXPECT_NE(error_of({{"type", "plan"},
                      {"stations", {{{"s", 120}, {"offset", 0}, {"v", 13}}, {{"s", 130}, {"offset", 0}, {"v", 13}}}}})
                .find("from the car"),
            std::string::npos);
  EXPECT_NE(error_of({{"type", "plan"}, {"stations", {good, {{"s", 1e6}, {"offset", 0}, {"v", 13}}}}})
                .find("not on the route"),
            std::string::npos);
  EXPECT_FALSE(app::protocol::ready_error(R"({"type": "ready", "protocol": 1})"));
  EXPECT_TRUE(app::protocol::ready_error(R"({"type": "ready", "protocol": 2})"));
}

// An external planner is sent the speed limits it knows: a change only once it is in view.
TEST(ExternalPlanner, IsToldOfASpeedLimitWhenItComesIntoView) {
  app::DriveSpec spec = external("s-bend", "/usr/bin/python3 " + kExamples + "lane_centre.py");
  spec.disturbances = {{"speed_limits", {{{"s_start", 120}, {"s_end", 150}, {"v_max_kmh", 20}, {"revealed_m", 80}}}}};
  const app::DriveResult r = app::drive(spec);
  ASSERT_TRUE(r.tracked.log.completed());
  const app::DriveResult free = app::drive(external("s-bend", "/usr/bin/python3 " + kExamples + "lane_centre.py"));
  for (std::size_t k = 0; k < r.executed.rows.size(); ++k) {
    const planner::PlanRow& row = r.executed.rows[k];
    if (row.s < 30.0) {
      EXPECT_EQ(row.v, free.executed.rows[k].v) << "s = " << row.s;  // not in view yet
    }
    if (row.s > 120.5 && row.s < 149.5) {
      EXPECT_LT(row.v, 20.0 / 3.6 + 0.05) << "s = " << row.s;
    }
  }
}
