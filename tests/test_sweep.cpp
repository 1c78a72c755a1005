// Sweeps: cartesian expansion, shard partition, resume, failing runs recorded, merge.
#include "calmride/core/input_error.hpp"
#include "calmride/output/run_directory.hpp"
#include "sweep.hpp"

#include "scratch.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "calmride/output/files.hpp"

using namespace calmride;
using namespace calmride::app::sweep;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
fs::path fresh(const std::string& name) {
  return test::scratch_dir(name) / "sweep";  // not yet created
}
// Two fast plan-only runs on urban-corner and one whose target is unreachable.
json cheap_config() { return json{{"scenarios", {"urban-corner"}}, {"objectives", {"ma"}}, {"weights", {1.0, 4.0}}}; }
}  // namespace

TEST(Sweep, CartesianExpansionAndIds) {
  const json config = {{"scenarios", {"s-bend", "roundabout"}},
                       {"objectives", {"ms", "ma"}},
                       {"modes", {"integral", "rh"}},
                       {"preview", {{3, 0.2}, {5, 0.5}}},
                       {"target_times", {15, 18, 21}},
                       {"track",
                        {{"controllers", {"stanley", "lqr"}},
                         {"vehicles", {{{"name", "nominal"}}, {{"name", "light"}, {"mass", 1400}}}}}}};
  const std::vector<RunSpec> runs = expand(config, "study.json");
  // scenarios 2 x objectives 2 x (integral 1 + rh 2) x targets 3 x controllers 2 x models 1 x vehicles 2
  EXPECT_EQ(runs.size(), 2u * 2u * 3u * 3u * 2u * 2u);
  std::set<std::string> ids;
  for (const RunSpec& r : runs) ids.insert(r.id());
  EXPECT_EQ(ids.size(), runs.size());
  EXPECT_EQ(runs.front().id(), expand(config, "study.json").front().id());  // stable
  const std::vector<RunSpec> listed = expand(json{{"runs",
                                                   {{{"scenario", "s-bend"}, {"weight", 2.0}},
                                                    {{"mode", "rh"}, {"tp", 3}, {"ts", 0.5}, {"target_time", 70}}}}},
                                             "list.json");
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[1].mode, RunMode::rh);
  // A solver named for the grid or a run joins the id; none keeps the ids as they were.
  json with_solver = config;
  with_solver["solver"] = "calmride";
  const std::vector<RunSpec> own = expand(with_solver, "study.json");
  EXPECT_EQ(own.front().solver, calmride::planner::SolverChoice::calmride);
  EXPECT_NE(own.front().id(), runs.front().id());
  EXPECT_EQ(expand(json{{"runs", {{{"weight", 2.0}, {"solver", "calmride"}}}}}, "list.json").front().solver,
            calmride::planner::SolverChoice::calmride);
  // Planner options (the paper's formulation, say) likewise, for the grid or a run.
  json paper = config;
  paper["planner"] = {{"kinematics", "paper"}};
  const std::vector<RunSpec> reproduced = expand(paper, "study.json");
  EXPECT_EQ(reproduced.front().planner, json({{"kinematics", "paper"}}));
  EXPECT_NE(reproduced.front().id(), runs.front().id());
  EXPECT_EQ(expand(json{{"runs", {{{"weight", 2.0}, {"planner", {{"kinematics", "paper"}}}}}}}, "list.json")
                .front()
                .planner["kinematics"],
            "paper");
}

TEST(Sweep, BadConfigsAreInputErrors) {
  EXPECT_THROW(expand(json{{"scenarios", {"s-bend"}}}, "c.json"), InputError);                 // no weights or targets
  EXPECT_THROW(expand(json{{"weights", {1}}, {"target_times", {60}}}, "c.json"), InputError);  // both
  EXPECT_THROW(expand(json{{"modes", {"rh"}}, {"weights", {1}}}, "c.json"), InputError);       // rh without preview
  EXPECT_THROW(expand(json{{"weights", {1}}, {"objectvies", {"ms"}}}, "c.json"), InputError);  // typo
  EXPECT_THROW(expand(json{{"weights", {1}}, {"objectives", {"mse"}}}, "c.json"), InputError);
  EXPECT_THROW(expand(json{{"weights", {1}}, {"solver", "snopt"}}, "c.json"), InputError);
  try {
    expand(json{{"weights", {1}}, {"planner", {{"kinematics", "polyline"}}}}, "c.json");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "kinematics");
    EXPECT_NE(e.source().find("c.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(expand(json{{"weights", {1}}, {"planner", "paper"}}, "c.json"), InputError);
  EXPECT_THROW(expand(json{{"weights", {1}}, {"track", {{"vehicles", {{{"name", "x"}, {"mass", -3}}}}}}}, "c.json"),
               InputError);
  // No vehicles, or an object where the list belongs (were 0 runs, or an internal error).
  EXPECT_THROW(expand(json{{"weights", {1}}, {"track", {{"vehicles", json::array()}}}}, "c.json"), InputError);
  EXPECT_THROW(expand(json{{"weights", {1}}, {"track", {{"vehicles", {{"name", "x"}}}}}}, "c.json"), InputError);
  EXPECT_THROW(parse_shard("3/3", "test"), InputError);
  EXPECT_THROW(parse_shard("a/b", "test"), InputError);
  EXPECT_THROW(parse_shard("0/1/2", "test"), InputError);
}

// A grid is counted before it is expanded: a billion runs are refused at once
// (they were expanded into memory: std::bad_alloc after 18 s), saying how many.
TEST(Sweep, AGridOfTooManyRunsIsRefusedBeforeItIsExpanded) {
  json many = json::array(), previews = json::array(), seeds = json::array();
  for (int i = 0; i < 1000; ++i) {
    many.push_back(1.0 + i), seeds.push_back(i);
    previews.push_back({3.0 + 0.001 * i, 0.2});
  }
  const json config = {{"modes", {"drive"}}, {"preview", previews}, {"weights", many}, {"seeds", seeds}};
  try {
    expand(config, "huge.json");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.value(), "1000000000 runs") << e.what();
    EXPECT_NE(std::string(e.what()).find("at most 100000"), std::string::npos) << e.what();
  }
  // The count is the expansion's: a grid just within the limit and the config above, cut down.
  const json fits = {{"modes", {"integral", "rh"}},
                     {"preview", {{3, 0.2}, {4, 0.2}}},
                     {"weights", {1, 2, 3}},
                     {"objectives", {"ms", "ma"}}};
  EXPECT_EQ(expand(fits, "c.json").size(), 2u * 3u * 3u);
  json runs = json::array();
  for (int i = 0; i <= kMaxRuns; ++i) runs.push_back({{"weight", 1.0}});
  EXPECT_THROW(expand(json{{"runs", runs}}, "list.json"), InputError);
}

// A run's id is its identity across sessions (a resumed sweep skips what it
// finds): these were computed before RunSpec's fields were typed and must not move.
TEST(Sweep, RunIdsAreStable) {
  const std::vector<RunSpec> grid = expand(json::parse(R"({"scenarios": ["urban-corner"], "objectives": ["ms", "ma"],
      "weights": [2, 4], "track": {"controllers": ["stanley", "lqr"], "models": ["tire", "raycast"]}})"),
                                           "c.json");
  ASSERT_EQ(grid.size(), 16u);
  EXPECT_EQ(grid[0].id(), "5f3bb66f668e2b70");
  EXPECT_EQ(grid[1].id(), "edd87f82d4d5ac0f");
  const std::vector<RunSpec> listed = expand(json::parse(R"({"runs": [
      {"scenario": "exit-ramp", "objective": "ma", "weight": 5, "solver": "calmride"},
      {"scenario": "urban-corner", "mode": "rh", "tp": 4, "ts": 0.2, "target_time": 30, "controller": "pure-pursuit",
       "model": "raycast"},
      {"scenario": "urban-corner", "mode": "drive", "tp": 4, "ts": 0.2, "weight": 2, "seed": 3}]})"),
                                             "c.json");
  ASSERT_EQ(listed.size(), 3u);
  EXPECT_EQ(listed[0].id(), "f10ea9ca6e1be729");
  EXPECT_EQ(listed[1].id(), "a29e913a4fc35617");
  EXPECT_EQ(listed[2].id(), "8c674029d6086f82");
}

// The run service's rules (app::validate), met through a config: the run's
// field in the config and the service's own words.
TEST(Sweep, RunsMeetTheRunServicesRules) {
  for (const json& config :
       {json::parse(R"({"runs": [{"weight": 2, "target_time": 60}]})"),
        json::parse(R"({"runs": [{"scenario": "s-bend"}]})"), json::parse(R"({"weights": [1], "target_times": [60]})"),
        json::parse(R"({"scenarios": ["s-bend"]})")}) {
    try {
      expand(config, "c.json");
      ADD_FAILURE() << "accepted " << config.dump();
    } catch (const InputError& e) {
      EXPECT_NE(e.field().find("weight"), std::string::npos) << e.what();
      EXPECT_NE(e.problem().find("exactly one"), std::string::npos) << e.what();
    }
  }
  try {  // an enum's own parser names the choices
    expand(json::parse(R"({"weights": [1], "track": {"models": ["bicycle"]}})"), "c.json");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "track.models");
    EXPECT_NE(e.problem().find("raycast or tire"), std::string::npos) << e.what();
  }
  // The planner in the loop plans for the car that drives (app::set_car), as `calmride drive --vehicle`.
  const std::vector<RunSpec> runs = expand(json::parse(R"({"runs": [{"scenario": "urban-corner", "mode": "drive",
      "tp": 4, "ts": 0.2, "weight": 3, "deadline_ms": 1e9, "vehicle": "wide", "vehicle_overrides": {"body_width": 2.6}}]})"),
                                           "c.json");
  const fs::path dir = fresh("wide_drive");
  const json result = execute_run(runs.front(), dir);
  ASSERT_EQ(result.value("status", ""), "ok") << result.dump();
  const planner::Plan plan = output::RunDirectory(dir).read_plan();
  double largest = 0.0;
  for (const planner::PlanRow& row : plan.rows) largest = std::max(largest, std::abs(row.offset));
  EXPECT_LE(largest, 0.125 + 1e-6);  // 3.25 m lane: 1.625 - 1.3 - 0.2
}

TEST(Sweep, EveryRunIsInExactlyOneShard) {
  const std::vector<RunSpec> runs = expand(json{{"scenarios", {"s-bend", "roundabout", "urban-corner"}},
                                                {"objectives", {"ms", "ma"}},
                                                {"weights", {1, 2, 3, 4, 5}}},
                                           "c.json");
  for (int n = 1; n <= 7; ++n) {
    std::multiset<std::string> seen;
    for (int i = 0; i < n; ++i)
      for (const RunSpec& r : select_shard(runs, {i, n})) seen.insert(r.id());
    EXPECT_EQ(seen.size(), runs.size());
    for (const RunSpec& r : runs) EXPECT_EQ(seen.count(r.id()), 1u);
  }
}

TEST(Sweep, ResumeSkipsCompletedRunsAndFailuresAreRecorded) {
  const fs::path dir = fresh("resume");
  json config = cheap_config();
  std::vector<RunSpec> runs = expand(config, "c.json");
  RunSpec unreachable = runs.front();
  unreachable.weight.reset();
  unreachable.target_time = 5.0;  // 120 m at <= 30 km/h cannot take 5 s
  runs.push_back(unreachable);
  SweepSummary first = run_sweep(runs, dir, 2, {});
  EXPECT_EQ(first.done, 2);
  EXPECT_EQ(first.failed, 1);
  const std::vector<json> results = read_results(dir);
  ASSERT_EQ(results.size(), 3u);
  int failed = 0;
  for (const json& r : results)
    if (r["status"] == "failed") {
      ++failed;
      EXPECT_NE(r["error"].get<std::string>().find("not reachable"), std::string::npos);
    } else {
      EXPECT_GT(r["travel_time_s"].get<double>(), 10.0);
    }
  EXPECT_EQ(failed, 1);
  SweepSummary again = run_sweep(runs, dir, 2, {});
  EXPECT_EQ(again.skipped, 3);
  EXPECT_EQ(again.done + again.failed, 0);
  fs::remove_all(dir / "runs" / runs.front().id());
  SweepSummary partial = run_sweep(runs, dir, 2, {});
  EXPECT_EQ(partial.skipped, 2);
  EXPECT_EQ(partial.done, 1);
  EXPECT_TRUE(fs::exists(dir / "results.csv"));
}

// results.csv lists the runs in the order the config expands to (not by id),
// whether run at once or as shards merged.
TEST(Sweep, ResultsFollowTheExpansionOrder) {
  const std::vector<RunSpec> runs = expand(
      json{{"scenarios", {"urban-corner"}}, {"objectives", {"ma", "ms"}}, {"weights", {8.0, 1.0, 4.0}}}, "c.json");
  std::vector<std::string> expected;
  for (const RunSpec& r : runs) expected.push_back(r.id());
  std::vector<std::string> sorted = expected;
  std::sort(sorted.begin(), sorted.end());
  ASSERT_NE(sorted, expected);  // the hash order differs, so the test can tell
  const fs::path whole = fresh("whole"), a = fresh("order_a"), b = fresh("order_b"), merged = fresh("order_merged");
  run_sweep(runs, whole, 2, {});
  run_sweep(select_shard(runs, {0, 2}), a, 1, {});
  run_sweep(select_shard(runs, {1, 2}), b, 1, {});
  merge({a, b}, merged);
  std::vector<std::string> ids;
  for (const json& r : read_results(whole)) ids.push_back(r["id"]);
  EXPECT_EQ(ids, expected);
  std::ifstream one(whole / "results.csv"), two(merged / "results.csv");
  std::string line_one, line_two;
  std::getline(one, line_one), std::getline(two, line_two);  // headers
  for (const std::string& id : expected) {
    std::getline(one, line_one), std::getline(two, line_two);
    EXPECT_EQ(line_one.substr(0, 18), "\"" + id + "\"");
    EXPECT_EQ(line_two.substr(0, 18), "\"" + id + "\"");
  }
}

TEST(Sweep, MergeDetectsMissingAndDuplicateRuns) {
  const std::vector<RunSpec> runs = expand(cheap_config(), "c.json");
  const fs::path a = fresh("shard_a"), b = fresh("shard_b"), merged = fresh("merged");
  run_sweep(select_shard(runs, {0, 2}), a, 1, {});
  run_sweep(select_shard(runs, {1, 2}), b, 1, {});
  MergeReport clean = merge({a, b}, merged);
  EXPECT_EQ(clean.runs, 2);
  EXPECT_TRUE(clean.missing.empty());
  EXPECT_TRUE(clean.duplicates.empty());
  // Copy a's result into b: a duplicate. Remove b's own: missing.
  const std::string id_a = runs[0].id(), id_b = runs[1].id();
  fs::create_directories(b / "runs" / id_a);
  fs::copy_file(a / "runs" / id_a / "result.json", b / "runs" / id_a / "result.json");
  fs::remove_all(b / "runs" / id_b);
  MergeReport broken = merge({a, b}, merged);
  EXPECT_EQ(broken.duplicates, std::vector<std::string>{id_a});
  EXPECT_EQ(broken.missing, std::vector<std::string>{id_b});
  EXPECT_THROW(merge({fresh("not_a_sweep")}, merged), InputError);
}

#include "calmride/planner/integral.hpp"
#include "run_service.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/tracking/feasibility.hpp"
#include "report.hpp"
#include "test_support.hpp"
#include "tune.hpp"

TEST(Tune, FindsGainsAtLeastAsGoodAsTheDefaultsAndWritesUsableGains) {
  const scenarios::Route route(scenarios::load_scenario("urban-corner"));
  const planner::Plan plan = test::centre_plan(route, [](double) { return 6.0; });
  for (const char* method : {"nelder-mead", "grid"}) {
    TuneOptions o;
    o.controller = tracking::Controller::pure_pursuit;
    o.method = core::parse_enum(app::sweep::tune_method_names, method, "test", "method");
    o.max_evaluations = 15;
    o.space = {{"pure_pursuit.lookahead_time", 0.2, 1.5, 4}, {"pure_pursuit.min_lookahead", 1.0, 6.0, 3}};
    const TuneResult r = tune(plan, route, o);
    ASSERT_GE(r.evaluations.size(), 5u);
    const TuneEvaluation& defaults = r.evaluations.front();
    const TuneEvaluation& best = r.evaluations[r.best];
    EXPECT_TRUE(best.feasible) << method;
    EXPECT_LE(best.metric, defaults.metric) << method;
    // The written gains reproduce the best evaluation.
    const fs::path file = test::scratch_dir() / "gains.json";
    output::write_json_atomic(file, tracking::to_json(r.best_gains));
    const tracking::Gains g = tracking::read_gains(file.string());
    EXPECT_EQ(g.pure_pursuit.lookahead_time, best.values[0]);
    const tracking::SimLog log =
        tracking::simulate(plan, {}, vehicle::Model::tire, tracking::Controller::pure_pursuit, g);
    const tracking::FeasibilityReport f = tracking::analyse(plan, route, {}, log);
    EXPECT_NEAR(f.rms_lateral_error, best.metric, 1e-12);
  }
}

TEST(Report, WritesFiguresAndTablesFromSweepResults) {
  const fs::path dir = fresh("report");
  const std::vector<RunSpec> runs = expand(
      json{{"scenarios", {"urban-corner"}}, {"objectives", {"ms", "ma"}}, {"weights", {0.5, 2.0, 8.0}}}, "c.json");
  run_sweep(runs, dir, 2, {});
  const ReportFiles files = write_report(dir, dir / "report");
  EXPECT_EQ(files.runs, 6);
  EXPECT_TRUE(fs::exists(dir / "report" / "figure_integral_tradeoff.png"));
  std::ifstream in(dir / "report" / "report.md");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("| T (s) | D_MS of MS"), std::string::npos);
  EXPECT_NE(text.str().find("| MSI of MS (%) | MSI of MA (%) | MS lower by |"), std::string::npos);
  EXPECT_EQ(text.str().find("n/a"), std::string::npos) << text.str();  // every run has its predicted sickness
  for (const json& r : read_results(dir)) EXPECT_GT(r["msi_30_laps"].get<double>(), 0.0) << r.dump();
  EXPECT_THROW(write_report(fresh("empty"), dir), InputError);
}

// The receding-horizon loss is taken against the integral optimum solved at the
// run's own travel time: never negative beyond the solver's tolerance, the
// reference's time shift follows dD/dT = -W (checked against two solves), and a
// second report reads the cache instead of solving.
TEST(Report, RecedingLossesAreExactAndCachedAndTrackedRunsGetAClosedLoopSection) {
  const fs::path dir = fresh("report_rh");
  const std::vector<RunSpec> runs = expand(json{{"scenarios", {"urban-corner"}},
                                                {"objectives", {"ms"}},
                                                {"modes", {"integral", "rh"}},
                                                {"preview", {{3, 0.5}, {4, 0.5}}},
                                                {"weights", {1.0, 4.0}},
                                                {"track", {{"controllers", {"lqr"}}}}},
                                           "c.json");
  run_sweep(runs, dir, 2, {}, true);
  write_report(dir, dir / "report");
  auto read = [](const fs::path& f) {
    std::ifstream in(f);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  };
  const std::string md = read(dir / "report" / "report.md");
  int rows = 0;
  std::istringstream lines(md);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| 3.00 | 0.50 |", 0) != 0 && line.rfind("| 4.00 | 0.50 |", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream cs(line);
    for (std::string c; std::getline(cs, c, '|');) cells.push_back(c);
    const double loss =
        std::stod(cells.at(8));      // "| Tp | Ts | W | T | D | D on the stations | integral D at that T | loss | ..."
    EXPECT_GT(loss, -0.05) << line;  // % : within the 5 ms time tolerance's effect
    ++rows;
  }
  EXPECT_EQ(rows, 4) << md;  // one row per plan, not per tracked run
  for (const char* f :
       {"figure_receding_ms.png", "figure_peaks.png", "figure_profiles_ms.png", "figure_closed_loop.png"})
    EXPECT_TRUE(fs::exists(dir / "report" / f)) << f;
  EXPECT_NE(md.find("| lqr | tire | 6 |"), std::string::npos) << md;

  // The cache: one entry per RH plan, its time shift consistent with two solves around it.
  json cache = read_json_file((dir / "integral_reference.json").string());
  ASSERT_EQ(cache.size(), 4u);
  const json& entry = cache.begin().value();
  const double w = entry["weight"].get<double>(), t = entry["solved_travel_time_s"].get<double>();
  auto d_at = [&](double weight) {
    app::PlanSpec spec;
    spec.scenario = scenarios::parse_scenario_ref("urban-corner");
    spec.weight = weight;
    const planner::Plan p = app::plan(spec);
    return std::make_pair(p.travel_time(), p.metrics.d_ms);
  };
  const auto [t1, d1] = d_at(0.9 * w);
  const auto [t2, d2] = d_at(1.1 * w);
  EXPECT_GT(t1, t);
  EXPECT_LT(t2, t);
  EXPECT_NEAR((d2 - d1) / (t2 - t1), -w, 0.05 * w);
  cache.begin().value()["d_ms"] = 123.456;
  output::write_json_atomic(dir / "integral_reference.json", cache);
  write_report(dir, dir / "report");
  EXPECT_NE(read(dir / "report" / "report.md").find("| 123.46 |"), std::string::npos);
}

// mode "drive": the RH planner in the loop per run, with disturbances and
// seeds as axes; results carry the re-plan statistics and the verdict.
TEST(Sweep, DriveRunsWithDisturbanceAndSeedAxes) {
  const json config = {
      {"scenarios", {"urban-corner"}},
      {"modes", {"rh", "drive"}},
      {"preview", {{5, 0.2}}},
      {"weights", {3}},
      {"disturbances", {{{"name", "exact"}}, {{"name", "noisy"}, {"estimation", {{"position_noise", 0.02}}}}}},
      {"seeds", {1, 2}},
      {"deadline_ms", 1e9}};
  const std::vector<RunSpec> runs = expand(config, "drives.json");
  ASSERT_EQ(runs.size(), 1u + 2u * 2u);  // rh once; drive x 2 disturbances x 2 seeds
  std::set<std::string> ids;
  for (const RunSpec& r : runs) ids.insert(r.id());
  EXPECT_EQ(ids.size(), runs.size());
  EXPECT_EQ(runs[1].mode, RunMode::drive);
  EXPECT_EQ(runs[1].controller, calmride::tracking::Controller::stanley);  // a drive is always tracked
  const fs::path dir = fresh("drives");
  EXPECT_EQ(run_sweep(runs, dir, 2, {}).done, 5);
  std::map<std::string, json> by_id;
  for (const json& r : read_results(dir)) by_id[r["id"].get<std::string>()] = r;
  const json &exact1 = by_id[runs[1].id()], &exact2 = by_id[runs[2].id()], &noisy1 = by_id[runs[3].id()],
             &noisy2 = by_id[runs[4].id()];
  for (const json* r : {&exact1, &noisy1, &noisy2}) {
    EXPECT_EQ((*r)["status"], "ok") << r->dump();
    EXPECT_EQ((*r)["completed"], true);
    EXPECT_GT((*r)["replans"].get<int>(), 20);
    EXPECT_EQ((*r)["deadline_misses"].get<int>(), 0);
    EXPECT_TRUE(r->contains("verdict"));
  }
  EXPECT_EQ(exact1["d_ms"], exact2["d_ms"]);  // no noise: the seed does not matter
  EXPECT_NE(noisy1["d_ms"], noisy2["d_ms"]);  // noise: it does
  EXPECT_GT(noisy1["plan_jump_mean_m"].get<double>(), exact1["plan_jump_mean_m"].get<double>());
  std::ifstream csv(dir / "results.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* column :
       {"disturbances", "seed", "replans", "latency_p99_ms", "deadline_misses", "drive_fallbacks", "plan_jump_max_m"})
    EXPECT_NE(header.find(column), std::string::npos) << column;
  // The report gives drives their own table, and keeps them out of the integral planner's.
  write_report(dir, dir / "report");
  std::ifstream in(dir / "report" / "report.md");
  std::stringstream report;
  report << in.rdbuf();
  EXPECT_NE(report.str().find("## Drives: the planner in the loop"), std::string::npos);
  EXPECT_EQ(report.str().find("## Integral"), std::string::npos);
  EXPECT_NE(report.str().find("| ms | 5.0 | 0.2 | 3.000 | calmride | noisy | 2 |"), std::string::npos) << report.str();
  EXPECT_THROW(expand(json{{"modes", {"drive"}},
                           {"preview", {{5, 0.2}}},
                           {"weights", {1}},
                           {"disturbances", {{{"name", "x"}, {"wind", 1}}}}},
                      "c.json"),
               InputError);
  EXPECT_THROW(expand(json{{"modes", {"drive"}}, {"weights", {1}}}, "c.json"), InputError);  // no preview
}

// A run list names a CommonRoad route as --lanelet and --planning-problem do: the
// selection joins the run's scenario reference (and so its id).
TEST(Sweep, RunListsNameCommonRoadRoutes) {
  const std::string file = std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/USA_Lanker-1_1_T-1.xml";
  const std::string example = std::string(CALMRIDE_SOURCE_DIR) + "/examples/commonroad/ZAM_Calmride-1_1_T-1.xml";
  const std::vector<RunSpec> runs =
      expand(json{{"runs",
                   {{{"scenario", file}, {"lanelet", "3419,3432,3440"}, {"weight", 1.0}},
                    {{"scenario", example}, {"lanelet", "100,101"}, {"planning_problem", "1"}, {"weight", 1.0}}}}},
             "list.json");
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].scenario, file + "#lanelet=3419,3432,3440");
  EXPECT_EQ(runs[1].scenario, example + "#lanelet=100,101&problem=1");
  EXPECT_NE(runs[0].id(), runs[1].id());
  EXPECT_THROW(expand(json{{"runs", {{{"scenario", file}, {"lanelet", "3419,,3432"}, {"weight", 1.0}}}}}, "list.json"),
               InputError);
}
