// End-to-end tests of the calmride program: help, exit codes, outputs, errors.
#include "program.hpp"
#include "scratch.hpp"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <tuple>
#include <utility>

namespace fs = std::filesystem;

namespace {

using Result = calmride::test::ProgramResult;

// calmride with these blank-separated arguments, without a shell.
Result run(const std::string& args) {
  std::vector<std::string> argv = calmride::test::split_words(args);
  argv.insert(argv.begin(), CALMRIDE_BIN);
  return calmride::test::run_program(argv);
}

fs::path scratch(const std::string& name) { return calmride::test::scratch_dir(name); }

using calmride::test::slurp;

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

}  // namespace

TEST(Cli, HelpAndVersion) {
  for (const char* args : {"--help", "scenarios --help", "route --help", "plan --help", "drive --help", "track --help",
                           "render --help", "plot --help", "synth-log --help", "sickness --help", "evaluate --help",
                           "sweep --help", "merge --help", "report --help", "tune --help", "run --help"}) {
    const Result r = run(args);
    EXPECT_EQ(r.code, 0) << args << "\n" << r.out;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << args;
  }
  const Result v = run("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.out.find("calmride 0."), std::string::npos) << v.out;
}

// --progress prints progress lines on a non-terminal stderr (the tests' pipe), at most one a second; -q wins.
TEST(Cli, ProgressLinesOnRequest) {
  const fs::path dir = scratch("progress");
  const Result shown =
      run("--progress plan --scenario s-bend --objective ma --target-time 14 --out " + (dir / "a").string());
  ASSERT_EQ(shown.code, 0) << shown.out;
  EXPECT_NE(shown.out.find("calmride: solve 1: W = 1.0000, T = "), std::string::npos) << shown.out;
  const Result silent =
      run("--progress -q plan --scenario s-bend --objective ma --target-time 14 --out " + (dir / "b").string());
  ASSERT_EQ(silent.code, 0);
  EXPECT_EQ(silent.out.find("calmride: solve"), std::string::npos) << silent.out;
  const Result plain = run("plan --scenario s-bend --objective ma --target-time 14 --out " + (dir / "c").string());
  EXPECT_EQ(plain.out.find("calmride: solve"), std::string::npos) << plain.out;  // not a terminal, not asked
  // Issue 34 item 19: the global flags also after the subcommand, as users type them.
  const Result after =
      run("plan --scenario s-bend --objective ma --target-time 14 --out " + (dir / "d").string() + " --progress");
  ASSERT_EQ(after.code, 0) << after.out;
  EXPECT_NE(after.out.find("calmride: solve 1: W = 1.0000, T = "), std::string::npos) << after.out;
  const Result quiet_after =
      run("plan --scenario s-bend --objective ma --target-time 14 --progress -q --out " + (dir / "e").string());
  ASSERT_EQ(quiet_after.code, 0) << quiet_after.out;
  EXPECT_EQ(quiet_after.out.find("calmride: solve"), std::string::npos) << quiet_after.out;
  EXPECT_EQ(run("plan --scenario s-bend --weight 1 --bogus --out " + (dir / "f").string()).code, 2);
}

TEST(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
  EXPECT_EQ(run("plan --out " + (scratch("usage") / "x").string() + " --objective zz --weight 1").code, 2);
  EXPECT_EQ(run("plan --out " + (scratch("usage") / "x").string() + " --weight 1 --target-time 60").code, 2);
  const Result missing = run("plan --scenario s-bend --out " + (scratch("noweight") / "x").string());
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.out.find("--weight/--target-time"), std::string::npos) << missing.out;
  EXPECT_FALSE(fs::exists(scratch("noweight") / "x"));  // checked before the run directory is made
}

TEST(Cli, ScenariosListsTheBuiltins) {
  const Result r = run("scenarios");
  EXPECT_EQ(r.code, 0);
  for (const char* name : {"a12-exit", "s-bend", "roundabout", "urban-corner"})
    EXPECT_NE(r.out.find(name), std::string::npos);
}

TEST(Cli, RouteSummaryAndCsv) {
  const fs::path dir = scratch("route");
  const Result r = run("route --scenario a12-exit --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("11 (4 left, 7 right)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("roundabouts   2"), std::string::npos) << r.out;
  const std::string csv = slurp(dir / "route.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "s,x,y,heading,curvature,y_min,y_max,v_min,v_max");
  EXPECT_EQ(slurp(dir / "figure_route.png").substr(1, 3), "PNG");
  const nlohmann::json meta = nlohmann::json::parse(slurp(dir / "route.json"));
  EXPECT_EQ(meta["scenario"], "a12-exit");
  EXPECT_EQ(meta["stations"].get<std::size_t>() + 1,
            static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')));
  EXPECT_TRUE(meta["map_frame"].is_null());  // a JSON road has no georeferenced frame
}

// An OpenDRIVE header's offset and geoReference reach route.json: the route's ends in
// the georeferenced frame, the offset and the PROJ string.
TEST(Cli, RouteJsonCarriesTheOpenDriveMapFrame) {
  const fs::path dir = scratch("mapframe");
  write(dir / "geo.xodr",
        "<?xml version=\"1.0\"?><OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"><geoReference>+proj=utm "
        "+zone=32</geoReference><offset x=\"1000\" y=\"2000\" z=\"0\" hdg=\"0\"/></header><road id=\"1\" "
        "length=\"100\" junction=\"-1\"><link/><planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" "
        "length=\"100\"><line/></geometry></planView><lanes><laneSection s=\"0\"><center><lane id=\"0\" "
        "type=\"none\"/></center><right><lane id=\"-1\" type=\"driving\"><width sOffset=\"0\" a=\"3.5\" b=\"0\" "
        "c=\"0\" d=\"0\"/></lane></right></laneSection></lanes></road></OpenDRIVE>");
  const Result r = run("route --scenario " + (dir / "geo.xodr").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("map frame     start at x 1000.000, y 1998.250 m"), std::string::npos) << r.out;
  const nlohmann::json frame = nlohmann::json::parse(slurp(dir / "out" / "route.json"))["map_frame"];
  EXPECT_EQ(frame["geo_reference"], "+proj=utm +zone=32");
  EXPECT_DOUBLE_EQ(frame["end"]["x"].get<double>(), 1100.0);
  EXPECT_DOUBLE_EQ(frame["end"]["y"].get<double>(), 1998.25);
}

TEST(Cli, BadScenarioFileNamesFileFieldAndValue) {
  const fs::path dir = scratch("badscenario");
  write(dir / "typo.json", R"({"name": "x", "start": {"x": 0, "y": 0, "heading_deg": 0}, "vehicle_width": 1.8,
    "station_spacing": 2, "initial_speed_kmh": 30, "segments": [{"type": "line", "lenght": 50}]})");
  const Result r = run("route --scenario " + (dir / "typo.json").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("typo.json"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("segments[0].length"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"lenght\" a misspelling"), std::string::npos) << r.out;
  write(dir / "broken.json", "{\n \"name\": \n}");
  const Result b = run("route --scenario " + (dir / "broken.json").string());
  EXPECT_EQ(b.code, 2);
  EXPECT_NE(b.out.find("line 3"), std::string::npos) << b.out;
}

TEST(Cli, PlanWritesCsvAndSummaryDeterministically) {
  const fs::path a = scratch("plan_a"), b = scratch("plan_b");
  const Result r = run("-q plan --scenario s-bend --objective ms --weight 1.5 --out " + a.string());
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_EQ(run("-q plan --scenario s-bend --objective ms --weight 1.5 --out " + b.string()).code, 0);
  const std::string csv = slurp(a / "plan.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "k,s,t,x,y,heading,offset,v,ax,ay,ax_w,ay_w,curvature,dt");
  EXPECT_EQ(csv, slurp(b / "plan.csv")) << "plan.csv must be byte-identical across runs";
  const nlohmann::json s = nlohmann::json::parse(slurp(a / "summary.json"));
  for (const char* key : {"scenario", "objective", "mode", "weight", "travel_time_s", "d_ms", "d_ma", "msdv",
                          "msdv_iso_wf", "peak_ax", "peak_ay", "peak_a", "solver"})
    EXPECT_TRUE(s.contains(key)) << key;
  for (const char* key : {"status", "iterations", "solve_time_s", "objective"})
    EXPECT_TRUE(s["solver"].contains(key)) << key;
  EXPECT_EQ(s["objective"], "ms");
  EXPECT_EQ(s["mode"], "integral");
}

// calmride's solver is the default; Ipopt, the reference, on request gives the same plan.
TEST(Cli, SolverChoiceGivesThePlanOfIpoptAndIsRecorded) {
  for (const std::string mode : {"integral", "rh"}) {
    const fs::path a = scratch("solver_ipopt_" + mode), b = scratch("solver_own_" + mode),
                   c = scratch("solver_opts_" + mode), d = scratch("solver_default_" + mode);
    const std::string base = "-q plan --scenario s-bend --objective ms --weight 1.5 --mode " + mode +
                             (mode == "rh" ? " --tp 3 --ts 0.2" : "");
    const Result ref = run(base + " --solver ipopt --out " + a.string());
    ASSERT_EQ(ref.code, 0) << ref.out;
    const Result own = run(base + " --solver calmride --out " + b.string());
    ASSERT_EQ(own.code, 0) << own.out;
    write(c / "opts.json", R"({"solver": {"name": "calmride"}})");
    ASSERT_EQ(run(base + " --options " + (c / "opts.json").string() + " --out " + c.string()).code, 0);
    ASSERT_EQ(run(base + " --out " + d.string()).code, 0);
    const nlohmann::json sa = nlohmann::json::parse(slurp(a / "summary.json")),
                         sb = nlohmann::json::parse(slurp(b / "summary.json"));
    EXPECT_EQ(sa["solver"]["name"], "ipopt");
    EXPECT_EQ(sb["solver"]["name"], "calmride") << mode;
    EXPECT_EQ(slurp(b / "plan.csv"), slurp(c / "plan.csv"));  // the option and the flag are one setting
    EXPECT_EQ(slurp(b / "plan.csv"), slurp(d / "plan.csv"));  // and the default
    EXPECT_NEAR(sb["travel_time_s"].get<double>(), sa["travel_time_s"].get<double>(), 1e-3) << mode;
    EXPECT_NEAR(sb["d_ms"].get<double>(), sa["d_ms"].get<double>(), 1e-4 * sa["d_ms"].get<double>()) << mode;
    if (mode == "rh") {
      EXPECT_EQ(sb["rh"]["solver_fallbacks"], 0);
    }
  }
  const Result bad = run("-q plan --scenario s-bend --weight 1 --solver snopt --out " + scratch("solver_bad").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("--solver"), std::string::npos) << bad.out;
}

TEST(Cli, NonConvergedSolveExitsOneAndKeepsExistingFiles) {
  const fs::path dir = scratch("noconv");
  write(dir / "opts.json", R"({"solver": {"max_iterations": 1}})");
  write(dir / "plan.csv", "previous contents");
  const std::string base =
      "-q plan --scenario s-bend --weight 1 --options " + (dir / "opts.json").string() + " --out " + dir.string();
  const Result r = run(base);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("Maximum_Iterations_Exceeded"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(dir / "plan.csv"), "previous contents");
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  const Result allowed = run(base + " --allow-suboptimal");
  EXPECT_EQ(allowed.code, 0) << allowed.out;
  const nlohmann::json s = nlohmann::json::parse(slurp(dir / "summary.json"));
  EXPECT_EQ(s["solver"]["status"], "Maximum_Iterations_Exceeded");
  EXPECT_EQ(s["solver"]["success"], false);
}

TEST(Cli, BadOptionsAndOutputPathsExitWithTwo) {
  const fs::path dir = scratch("badopts");
  write(dir / "opts.json", R"({"comfort": {"lateral_band_hz": [0.2, 0.2]}})");
  const Result r =
      run("plan --scenario s-bend --weight 1 --options " + (dir / "opts.json").string() + " --out " + dir.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("comfort.lateral_band_hz"), std::string::npos) << r.out;
  write(dir / "opts2.json", R"({"solver": {"max_iter": 5}})");
  const Result u =
      run("plan --scenario s-bend --weight 1 --options " + (dir / "opts2.json").string() + " --out " + dir.string());
  EXPECT_EQ(u.code, 2);
  EXPECT_NE(u.out.find("solver.max_iter"), std::string::npos) << u.out;
  write(dir / "a_file", "x");
  const Result o = run("plan --scenario s-bend --weight 1 --out " + (dir / "a_file").string());
  EXPECT_EQ(o.code, 2) << o.out;
  EXPECT_NE(o.out.find("not a directory"), std::string::npos) << o.out;
  const Result bad_scenario = run("plan --scenario no-such --weight 1 --out " + (dir / "never").string());
  EXPECT_EQ(bad_scenario.code, 2);
  EXPECT_FALSE(fs::exists(dir / "never")) << "a failed command must leave nothing behind";
  const Result t = run("plan --scenario urban-corner --objective ma --target-time 5 --out " + dir.string());
  EXPECT_EQ(t.code, 2) << t.out;
  EXPECT_NE(t.out.find("not reachable"), std::string::npos) << t.out;
}

TEST(Cli, TrackWritesAchievedLogAndFeasibility) {
  const fs::path dir = scratch("track");
  ASSERT_EQ(run("-q plan --scenario roundabout --objective ms --weight 2 --out " + dir.string()).code, 0);
  const Result r = run("-q track --plan " + dir.string() + " --controller stanley --model tire");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("verdict       feasible"), std::string::npos) << r.out;
  const std::string csv = slurp(dir / "achieved.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "t,x,y,z,heading,roll,pitch,v,ax,ay,yaw_rate,steer,drive_force,brake_force,lat_error,heading_error,speed_"
            "error,friction_use,az");
  EXPECT_TRUE(fs::exists(dir / "wheels.csv"));
  const nlohmann::json f = nlohmann::json::parse(slurp(dir / "feasibility.json"));
  EXPECT_EQ(f["verdict"], "feasible");
  EXPECT_TRUE(f["closed_loop"]["completed"].get<bool>());
  EXPECT_GT(f["sickness"]["msi_laps_pct"]["achieved"].get<double>(), 0.0);
  EXPECT_EQ(f["sickness"]["laps"], 30);
  // Same inputs, same bytes.
  const fs::path other = scratch("track2");
  ASSERT_EQ(run("-q track --plan " + dir.string() + " --out " + other.string()).code, 0);
  EXPECT_EQ(slurp(other / "achieved.csv"), csv);
  // --out elsewhere is a run directory of its own: it carries the plan, plot and render take it.
  EXPECT_EQ(slurp(other / "plan.csv"), slurp(dir / "plan.csv"));
  EXPECT_EQ(slurp(other / "summary.json"), slurp(dir / "summary.json"));
  EXPECT_EQ(run("-q plot --run " + other.string()).code, 0);
  EXPECT_TRUE(fs::exists(other / "figure_motion.png"));
  EXPECT_EQ(
      run("-q render --run " + other.string() + " --frames-dir " + (other / "frames").string() + " --start 2 --end 2")
          .code,
      0);
}

namespace {
nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(slurp(p)); }
}  // namespace

// The issue's example, in the paper's formulation: a12-exit MS at 60 s plans a peak
// of 10.3 m/s^2 > mu g and is judged infeasible; a friction circle of 7 m/s^2 with a
// light jerk penalty makes it drivable at the same travel time, for a few per cent more D_MS.
TEST(Cli, PlanLimitsTurnAnInfeasiblePlanFeasible) {
  const fs::path free = scratch("limits_free"), limited = scratch("limits_on");
  write(free / "paper.json", R"({"kinematics": "paper"})");
  write(limited / "limits.json", R"({"kinematics": "paper", "constraints": {"max_accel": 7.0, "jerk_weight": 0.05}})");
  const std::string base = "-q plan --objective ms --target-time 60 --solver calmride";
  ASSERT_EQ(run(base + " --options " + (free / "paper.json").string() + " --out " + free.string()).code, 0);
  ASSERT_EQ(run(base + " --options " + (limited / "limits.json").string() + " --out " + limited.string()).code, 0);
  for (const fs::path& dir : {free, limited}) ASSERT_EQ(run("-q track --plan " + dir.string()).code, 0) << dir;
  const nlohmann::json a = read_json(free / "summary.json"), b = read_json(limited / "summary.json");
  const nlohmann::json fa = read_json(free / "feasibility.json"), fb = read_json(limited / "feasibility.json");
  EXPECT_GT(a["peak_a"].get<double>(), 10.0);
  EXPECT_EQ(fa["verdict"], "infeasible");
  EXPECT_LE(b["peak_a"].get<double>(), 7.0 + 1e-6);
  EXPECT_EQ(fb["verdict"], "feasible") << fb.dump();
  EXPECT_NEAR(b["travel_time_s"].get<double>(), 60.0, 0.05);
  const double cost = b["d_ms"].get<double>() / a["d_ms"].get<double>() - 1.0;
  EXPECT_GT(cost, 0.0);  // the limits are active: comfort pays
  EXPECT_LT(cost, 0.06);
}

TEST(Cli, TrackRejectsBadInput) {
  const fs::path dir = scratch("trackbad");
  const Result missing = run("track --plan " + dir.string());
  EXPECT_EQ(missing.code, 2) << missing.out;
  EXPECT_NE(missing.out.find("plan.csv"), std::string::npos) << missing.out;
  write(dir / "plan.csv", "k,s,t\n0,0,0\n");
  const Result columns = run("track --plan " + dir.string());
  EXPECT_EQ(columns.code, 2);
  EXPECT_NE(columns.out.find("column x"), std::string::npos) << columns.out;
  ASSERT_EQ(run("-q plan --scenario s-bend --weight 1 --out " + dir.string()).code, 0);
  write(dir / "car.json", R"({"mass": -5})");
  const Result car = run("track --plan " + dir.string() + " --vehicle " + (dir / "car.json").string());
  EXPECT_EQ(car.code, 2);
  EXPECT_NE(car.out.find("mass"), std::string::npos) << car.out;
  EXPECT_EQ(run("track --plan " + dir.string() + " --controller frobnicate").code, 2);
}

TEST(Cli, RenderAndPlotARun) {
  const fs::path dir = scratch("render");
  ASSERT_EQ(run("-q plan --scenario s-bend --objective ma --weight 2 --out " + dir.string()).code, 0);
  const Result odd =
      run("render --run " + dir.string() + " --out " + (dir / "v.mp4").string() + " --width 321 --height 240");
  EXPECT_EQ(odd.code, 2) << odd.out;
  EXPECT_NE(odd.out.find("even"), std::string::npos) << odd.out;
  EXPECT_FALSE(fs::exists(dir / "v.mp4"));
  const Result video = run("-q render --run " + dir.string() + " --out " + (dir / "v.mp4").string() +
                           " --width 320 --height 180 --fps 5 --start 0 --end 2 --camera overview");
  EXPECT_EQ(video.code, 0) << video.out;
  EXPECT_TRUE(fs::exists(dir / "v.mp4"));
  const Result plot = run("-q plot --run " + dir.string() + " --format svg");
  EXPECT_EQ(plot.code, 0) << plot.out;
  EXPECT_TRUE(fs::exists(dir / "figure_motion.svg"));
  EXPECT_EQ(run("plot --run " + (dir / "missing").string()).code, 2);
}

TEST(Cli, SynthesiseAndEvaluateADrive) {
  const fs::path dir = scratch("drive");
  ASSERT_EQ(run("-q plan --scenario roundabout --objective ma --weight 2 --out " + dir.string()).code, 0);
  ASSERT_EQ(run("-q track --plan " + dir.string()).code, 0);
  EXPECT_EQ(run("synth-log --run " + dir.string() + " --outage 9:3 --out " + (dir / "x.csv").string()).code, 2);
  ASSERT_EQ(run("-q synth-log --run " + dir.string() + " --seed 3 --out " + (dir / "drive.csv").string()).code, 0);
  ASSERT_EQ(run("-q synth-log --run " + dir.string() + " --seed 3 --out " + (dir / "again.csv").string()).code, 0);
  EXPECT_EQ(slurp(dir / "drive.csv"), slurp(dir / "again.csv"));  // seeded
  const Result r = run("-q evaluate --log " + (dir / "drive.csv").string() + " --scenario roundabout --out " +
                       (dir / "eval").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json s = nlohmann::json::parse(slurp(dir / "eval" / "summary.json"));
  const nlohmann::json f = nlohmann::json::parse(slurp(dir / "feasibility.json"));
  EXPECT_NEAR(s["d_ma"].get<double>(), f["comfort"]["d_ma"]["achieved"].get<double>(),
              0.1 * f["comfort"]["d_ma"]["achieved"].get<double>());
  EXPECT_TRUE(fs::exists(dir / "eval" / "figure_fusion.png"));
  // Against the planners' trade-off from a sweep.
  write(dir / "study.json",
        R"({"scenarios": ["roundabout"], "objectives": ["ms", "ma"], "weights": [0.3, 1, 3, 10, 30]})");
  ASSERT_EQ(run("-q sweep --config " + (dir / "study.json").string() + " --out " + (dir / "study").string()).code, 0);
  const Result c = run("-q evaluate --log " + (dir / "drive.csv").string() + " --scenario roundabout --out " +
                       (dir / "eval").string() + " --compare " + (dir / "study").string());
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_NE(c.out.find("planner ma"), std::string::npos) << c.out;
  EXPECT_TRUE(fs::exists(dir / "eval" / "figure_compare.png"));
  const nlohmann::json cs = nlohmann::json::parse(slurp(dir / "eval" / "summary.json"));
  EXPECT_TRUE(cs["planners"].contains("ms"));
  // All of evaluate's files or none: a figure that cannot be written (a directory in its
  // place) leaves neither reconstructed.csv nor summary.json behind, nor the comparison figure.
  for (const std::string& compare : {std::string(), " --compare " + (dir / "study").string()}) {
    const fs::path blocked = dir / "blocked";
    fs::remove_all(blocked);
    fs::create_directories(blocked / "figure_fusion.png" / "x");
    const Result b = run("evaluate --log " + (dir / "drive.csv").string() + " --scenario roundabout --out " +
                         blocked.string() + compare);
    EXPECT_EQ(b.code, 2) << b.out;
    for (const char* name : {"reconstructed.csv", "summary.json", "figure_compare.png"})
      EXPECT_FALSE(fs::exists(blocked / name)) << name << compare;
  }
  write(dir / "bad.csv", "t,gps_x\n0,1\n");
  const Result bad =
      run("evaluate --log " + (dir / "bad.csv").string() + " --scenario roundabout --out " + (dir / "eval2").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("bad.csv"), std::string::npos) << bad.out;
}

// Predicted sickness of every kind of run: achieved (tracked), planned, a
// reconstructed human drive of the same car, and a head-frame motion file.
TEST(Cli, SicknessOfEveryKindOfRun) {
  const fs::path dir = scratch("sickness");
  ASSERT_EQ(run("-q plan --scenario roundabout --objective ms --weight 1 --out " + dir.string()).code, 0);
  const Result planned = run("sickness --run " + dir.string() + " --repeat 40 --out " + (dir / "planned").string());
  ASSERT_EQ(planned.code, 0) << planned.out;
  EXPECT_NE(planned.out.find("on the planned motion"), std::string::npos) << planned.out;
  ASSERT_EQ(run("-q track --plan " + dir.string()).code, 0);
  const Result achieved = run("sickness --run " + dir.string() + " --repeat 40");
  ASSERT_EQ(achieved.code, 0) << achieved.out;
  const nlohmann::json a = nlohmann::json::parse(slurp(dir / "sickness.json"));
  const nlohmann::json p = nlohmann::json::parse(slurp(dir / "planned" / "sickness.json"));
  EXPECT_EQ(a["motion"], "achieved");
  EXPECT_EQ(a["laps"], 40);
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "summary.json"))["sickness"], a);  // added to the run's summary
  const double msi_achieved = a["msi_final"].get<double>(), msi_planned = p["msi_final"].get<double>();
  EXPECT_GT(msi_planned, 0.5);
  EXPECT_NEAR(msi_achieved, msi_planned, 0.3 * msi_planned);  // the car drives what was planned, plus roll and pitch
  EXPECT_TRUE(a["msi_at_min"].contains("10"));
  const std::string csv = slurp(dir / "sickness.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "t,msi,conflict,sensed_x,sensed_y,sensed_z,internal_x,internal_y,internal_z");
  // Same inputs, same bytes.
  ASSERT_EQ(run("-q sickness --run " + dir.string() + " --repeat 40 --out " + (dir / "again").string()).code, 0);
  EXPECT_EQ(slurp(dir / "again" / "sickness.csv"), csv);

  // The same drive as a GPS + IMU log, reconstructed: planar, without the seat's lever arm and the roll.
  ASSERT_EQ(run("-q synth-log --run " + dir.string() + " --seed 1 --out " + (dir / "drive.csv").string()).code, 0);
  const Result eval = run("-q evaluate --log " + (dir / "drive.csv").string() + " --scenario roundabout --out " +
                          (dir / "eval").string());
  ASSERT_EQ(eval.code, 0) << eval.out;
  EXPECT_NE(eval.out.find("sickness      MSI (in1)"), std::string::npos) << eval.out;
  const Result human = run("-q sickness --run " + (dir / "eval").string() + " --repeat 40");
  ASSERT_EQ(human.code, 0) << human.out;
  const nlohmann::json h = nlohmann::json::parse(slurp(dir / "eval" / "sickness.json"));
  EXPECT_EQ(h["motion"], "reconstructed");
  EXPECT_NEAR(h["msi_final"].get<double>(), msi_achieved, 0.3 * msi_achieved);

  // A head-frame motion file: 10 min of 0.2 Hz vertical oscillation at 0.234 g rms.
  std::string motion = "t,fx,fy,fz,wx,wy,wz\n";
  for (int k = 0; k <= 60000; ++k) {
    const double t = 0.01 * k;
    motion += std::to_string(t) + ",0,0," +
              std::to_string(9.80665 + 0.234 * 9.80665 * std::sqrt(2.0) * std::sin(2 * M_PI * 0.2 * t)) + ",0,0,0\n";
  }
  write(dir / "motion.csv", motion);
  const Result head =
      run("-q sickness --motion " + (dir / "motion.csv").string() + " --out " + (dir / "head").string());
  ASSERT_EQ(head.code, 0) << head.out;
  const nlohmann::json m = nlohmann::json::parse(slurp(dir / "head" / "sickness.json"));
  EXPECT_EQ(m["motion"], "head");
  EXPECT_GT(m["msi_at_min"]["10"].get<double>(), 5.0);

  // Bad input: exit 2, naming the field; nothing written.
  const fs::path none = dir / "none";
  for (const std::string& args :
       {"sickness --run " + dir.string() + " --use bogus --out " + none.string(),
        "sickness --run " + dir.string() + " --seat 1,2 --out " + none.string(),
        "sickness --run " + dir.string() + " --repeat 0 --out " + none.string(),
        "sickness --run " + dir.string() + " --repeat 100000 --out " + none.string(),
        "sickness --run " + dir.string() + " --model wada2019 --out " + none.string(),
        "sickness --run " + (dir / "head").string() + " --use achieved --out " + none.string(),
        "sickness --motion " + (dir / "motion.csv").string(), "sickness --out " + none.string()}) {
    const Result bad = run(args);
    EXPECT_EQ(bad.code, 2) << args << "\n" << bad.out;
    EXPECT_FALSE(fs::exists(none)) << args;
  }
  write(dir / "jump.csv", "t,fx,fy,fz,wx,wy,wz\n0,0,0,9.8,0,0,0\n0,0,0,9.8,0,0,0\n");
  const Result jump = run("sickness --motion " + (dir / "jump.csv").string() + " --out " + none.string());
  EXPECT_EQ(jump.code, 2);
  EXPECT_NE(jump.out.find("column t"), std::string::npos) << jump.out;
  // CSV dialects: CRLF and "t, fx, ..." read as the plain file; a ragged row and a
  // huge value are refused naming the row and the value as written (1e308, not inf).
  std::string crlf = "t, fx, fy, fz, wx, wy, wz\r\n";
  for (int k = 0; k <= 100; ++k) crlf += std::to_string(0.01 * k) + ", 0, 0, 9.80665, 0, 0, 0\r\n";
  write(dir / "crlf.csv", crlf);
  const Result windows =
      run("-q sickness --motion " + (dir / "crlf.csv").string() + " --out " + (dir / "crlf").string());
  EXPECT_EQ(windows.code, 0) << windows.out;
  write(dir / "ragged.csv", "t,fx,fy,fz,wx,wy,wz\n0,0,0,9.8,0,0,0\n0.01,0,0,9.8,0,0,0,7\n");
  const Result ragged = run("sickness --motion " + (dir / "ragged.csv").string() + " --out " + none.string());
  EXPECT_EQ(ragged.code, 2);
  EXPECT_NE(ragged.out.find("row 3 = 8 values"), std::string::npos) << ragged.out;
  write(dir / "huge.csv", "t,fx,fy,fz,wx,wy,wz\n0,1e308,0,9.8,0,0,0\n0.01,0,0,9.8,0,0,0\n");
  const Result huge = run("sickness --motion " + (dir / "huge.csv").string() + " --out " + none.string());
  EXPECT_EQ(huge.code, 2);
  EXPECT_NE(huge.out.find("1e+308"), std::string::npos) << huge.out;
  EXPECT_EQ(huge.out.find("inf"), std::string::npos) << huge.out;
  EXPECT_FALSE(fs::exists(none));
}

// Character references in a file's attributes (&#27; ESC, &#10; a line break) reach
// neither the terminal as control characters nor start a line of their own: in the
// listing, in reports and in error messages.
TEST(Cli, ControlCharactersFromFilesArePrintedEscaped) {
  const fs::path dir = scratch("escapes");
  write(dir / "evil.xodr", R"(<?xml version="1.0"?>
<OpenDRIVE><header revMajor="1" revMinor="6" name="x&#27;[2Jy"/>
<road name="evil&#10;calmride: error: forged&#27;[31m" length="100" id="1&#27;[2J" junction="-1">
<planView><geometry s="0" x="0" y="0" hdg="0" length="100"><line/></geometry></planView>
<lanes><laneSection s="0"><center><lane id="0" type="none"/></center>
<right><lane id="-1" type="driving"><width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane></right></laneSection></lanes>
</road></OpenDRIVE>
)");
  const Result list = run("scenarios --file " + (dir / "evil.xodr").string());
  EXPECT_EQ(list.code, 0) << list.out;
  const Result bad = run("-q plan --scenario " + (dir / "evil.xodr").string() + " --lane -2 --weight 2 --out " +
                         (dir / "none").string());
  EXPECT_EQ(bad.code, 2) << bad.out;
  const Result route = run("route --scenario " + (dir / "evil.xodr").string());
  EXPECT_EQ(route.code, 0) << route.out;
  for (const Result* r : {&list, &bad, &route}) {
    EXPECT_EQ(r->out.find('\x1b'), std::string::npos) << r->out;
    EXPECT_EQ(r->out.find("\ncalmride: error: forged"), std::string::npos) << r->out;
  }
  EXPECT_NE(list.out.find("evil\\ncalmride: error: forged\\x1b[31m"), std::string::npos) << list.out;
  EXPECT_NE(bad.out.find("road 1\\x1b[2J"), std::string::npos) << bad.out;
  EXPECT_EQ(std::count(bad.out.begin(), bad.out.end(), '\n'), 1) << bad.out;  // one line
}

TEST(Cli, SweepShardsMergeAndReport) {
  const fs::path dir = scratch("sweep");
  write(dir / "study.json", R"({"scenarios": ["urban-corner"], "objectives": ["ms", "ma"], "weights": [1, 4]})");
  for (int i = 0; i < 2; ++i) {
    const Result r = run("-q sweep --config " + (dir / "study.json").string() + " --jobs 2 --shard " +
                         std::to_string(i) + "/2 --out " + (dir / ("shard" + std::to_string(i))).string());
    ASSERT_EQ(r.code, 0) << r.out;
  }
  const Result m =
      run("merge " + (dir / "shard0").string() + " " + (dir / "shard1").string() + " --out " + (dir / "all").string());
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_NE(m.out.find("merged        4 runs"), std::string::npos) << m.out;
  EXPECT_NE(m.out.find("missing       0"), std::string::npos) << m.out;
  const Result rep = run("-q report --results " + (dir / "shard0").string());
  EXPECT_EQ(rep.code, 0) << rep.out;
  write(dir / "bad.json", R"({"scenarios": ["urban-corner"], "weight": [1]})");
  EXPECT_EQ(run("sweep --config " + (dir / "bad.json").string() + " --out " + (dir / "x").string()).code, 2);
  EXPECT_EQ(run("sweep --config " + (dir / "study.json").string() + " --shard 2/2 --out " + (dir / "x").string()).code,
            2);
}

// The same inputs give the same plan through plan and sweep, including a
// scenario's "planner" object (sweep used to drop it), and the same tracked
// comfort through track and tune.
TEST(Cli, SameInputsGiveTheSamePlanThroughPlanSweepAndTune) {
  const fs::path dir = scratch("cross");
  std::string scenario = slurp(fs::path(CALMRIDE_SOURCE_DIR) / "scenarios/data/s-bend.json");
  scenario.insert(scenario.rfind('}'),
                  R"(, "planner": {"comfort": {"lateral_band_hz": [0.05, 0.5], "tail_duration": 20}})");
  write(dir / "tuned-filters.json", scenario);
  const std::string scenario_file = (dir / "tuned-filters.json").string();

  ASSERT_EQ(
      run("-q plan --scenario " + scenario_file + " --objective ms --weight 2 --out " + (dir / "plan").string()).code,
      0);
  ASSERT_EQ(run("-q plan --scenario s-bend --objective ms --weight 2 --out " + (dir / "plain").string()).code, 0);
  const nlohmann::json planned = read_json(dir / "plan" / "summary.json"),
                       plain = read_json(dir / "plain" / "summary.json");
  ASSERT_NE(planned["d_ms"].get<double>(), plain["d_ms"].get<double>()) << "the overrides must change the plan";

  write(dir / "sweep.json", R"({"scenarios": [")" + scenario_file + R"("], "objectives": ["ms"], "weights": [2],
    "track": {"controllers": ["stanley"], "models": ["tire"]}})");
  ASSERT_EQ(
      run("-q sweep --config " + (dir / "sweep.json").string() + " --jobs 1 --out " + (dir / "sweep").string()).code,
      0);
  nlohmann::json result;
  for (const auto& entry : fs::directory_iterator(dir / "sweep" / "runs"))
    result = read_json(entry.path() / "result.json");
  ASSERT_EQ(result["status"], "ok") << result.dump();
  for (const char* key : {"d_ms", "d_ma", "msdv", "peak_ax", "peak_ay", "travel_time_s"})
    EXPECT_EQ(result[key].get<double>(), planned[key].get<double>()) << key;

  // Tracking: track, the sweep's tracked run and tune's defaults evaluation agree. track
  // reads the plan back from plan.csv (10 significant digits), the sweep tracks it in memory.
  ASSERT_EQ(run("-q track --plan " + (dir / "plan").string()).code, 0);
  const nlohmann::json f = read_json(dir / "plan" / "feasibility.json");
  auto near = [](double a, double b) { return std::abs(a - b) <= 1e-6 * std::abs(b); };
  EXPECT_PRED2(near, result["achieved_d_ms"].get<double>(), f["comfort"]["d_ms"]["achieved"].get<double>());
  EXPECT_PRED2(near, result["rms_lat_error"].get<double>(), f["closed_loop"]["rms_lateral_error"].get<double>());
  write(dir / "space.json", R"({"params": [{"name": "stanley.gain", "min": 1, "max": 4, "steps": 2}]})");
  ASSERT_EQ(run("-q tune --plan " + (dir / "plan").string() + " --space " + (dir / "space.json").string() +
                " --method grid --metric d_ms_gap --out " + (dir / "tune").string())
                .code,
            0);
  const std::string tune_csv = slurp(dir / "tune" / "tune.csv");
  const std::string first_row = tune_csv.substr(tune_csv.find('\n') + 1);
  const double defaults_gap = std::stod(first_row.substr(first_row.find(',', first_row.find(',') + 1) + 1));
  const double gap =
      std::abs(f["comfort"]["d_ms"]["achieved"].get<double>() / f["comfort"]["d_ms"]["planned"].get<double>() - 1.0);
  EXPECT_NEAR(defaults_gap, gap, 1e-9 * std::max(1.0, gap));  // tune.csv prints 10 significant digits
}

// The main job plans exactly what `plan` does for the same request.
TEST(Cli, RunPlansWhatPlanPlans) {
  const fs::path dir = scratch("run_vs_plan");
  ASSERT_EQ(run("-q plan --scenario a12-exit --objective ms --target-time 69 --out " + (dir / "plan").string()).code,
            0);
  const Result r = run("-q run --no-video --out-root " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(slurp(dir / "plan" / "plan.csv"), slurp(dir / "a12-exit-ms-integral-69s" / "plan.csv"));
  const nlohmann::json a = read_json(dir / "plan" / "summary.json"),
                       b = read_json(dir / "a12-exit-ms-integral-69s" / "summary.json");
  for (const char* key : {"d_ms", "d_ma", "weight", "travel_time_s"}) EXPECT_EQ(a[key], b[key]) << key;
}

TEST(Cli, PlanChecksDerivativesOnRequest) {
  const Result r = run("-q plan --scenario s-bend --objective ms --weight 1 --check-derivatives --out " +
                       scratch("dercheck").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const std::size_t at = r.out.find("derivatives   max relative error: gradient ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const double gradient_error =
      std::stod(r.out.substr(at + std::string("derivatives   max relative error: gradient ").size()));
  EXPECT_LT(gradient_error, 1e-6);
}

namespace {
// Largest |offset| in a plan.csv (column 7).
double largest_offset(const fs::path& plan_csv) {
  std::istringstream in(slurp(plan_csv));
  std::string line;
  std::getline(in, line);
  double largest = 0.0;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string cell;
    for (int i = 0; i < 7; ++i) std::getline(row, cell, ',');
    largest = std::max(largest, std::abs(std::stod(cell)));
  }
  return largest;
}
}  // namespace

// The lateral bounds come from the car planned for: a wider body leaves less room.
TEST(Cli, PlanForAVehicleUsesItsBodyWidth) {
  const fs::path dir = scratch("plan_vehicle");
  write(dir / "wide.json", R"({"body_width": 2.9})");  // lane 3.5 m: y_max = 1.75 - 1.45 - 0.2 = 0.1 m
  ASSERT_EQ(run("-q plan --scenario s-bend --objective ms --weight 1 --out " + (dir / "default").string()).code, 0);
  const Result r = run("-q plan --scenario s-bend --objective ms --weight 1 --vehicle " + (dir / "wide.json").string() +
                       " --out " + (dir / "wide").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_GT(largest_offset(dir / "default" / "plan.csv"), 0.2);
  EXPECT_LE(largest_offset(dir / "wide" / "plan.csv"), 0.1 + 1e-6);
  write(dir / "too_wide.json", R"({"body_width": 3.3})");
  const Result bad = run("-q plan --scenario s-bend --weight 1 --vehicle " + (dir / "too_wide.json").string() +
                         " --out " + (dir / "x").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("vehicle_width"), std::string::npos) << bad.out;
}

// The planner in the loop plans for the car that drives (app::set_car): urban-corner's
// 3.25 m lane leaves a 2.6 m car 1.625 - 1.3 - 0.2 = 0.125 m either side.
TEST(Cli, DriveWithAVehiclePlansForItsBodyWidth) {
  const fs::path dir = scratch("drive_vehicle");
  write(dir / "wide.json", R"({"body_width": 2.6})");
  const Result r = run("-q drive --scenario urban-corner --weight 3 --vehicle " + (dir / "wide.json").string() +
                       " --out " + (dir / "wide").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_LE(largest_offset(dir / "wide" / "plan.csv"), 0.125 + 1e-6);
  // The main job too, when it drives a car of its own.
  const Result main_job = run("-q run --scenario urban-corner --weight 3 --no-video --vehicle " +
                              (dir / "wide.json").string() + " --out-root " + (dir / "runs").string());
  ASSERT_EQ(main_job.code, 0) << main_job.out;
  EXPECT_LE(largest_offset(dir / "runs" / "urban-corner-ms-integral-W3" / "plan.csv"), 0.125 + 1e-6);
  // An external planner has no weight to search for a target time (app::validate(DriveSpec)).
  const Result external =
      run("drive --scenario urban-corner --planner-cmd true --target-time 30 --out " + (dir / "external").string());
  EXPECT_EQ(external.code, 2);
  EXPECT_NE(external.out.find("--target-time"), std::string::npos) << external.out;
  EXPECT_FALSE(fs::exists(dir / "external"));
}

// Two identical runs write identical run directories: every file byte for byte,
// summary.json apart from the solver's wall-clock time. (Same directory name in
// two places: figure titles name the run.)
TEST(Cli, IdenticalRunsWriteIdenticalDirectories) {
  const fs::path dir = scratch("twice");
  for (const char* copy : {"1", "2"}) {
    const std::string out = (dir / copy / "run").string();
    ASSERT_EQ(run("-q plan --scenario s-bend --objective ms --weight 2 --out " + out).code, 0);
    ASSERT_EQ(run("-q track --plan " + out + " --controller lqr --model raycast").code, 0);
    ASSERT_EQ(run("-q plot --run " + out + " --format svg").code, 0);
  }
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir / "1" / "run")) {
    const fs::path other = dir / "2" / "run" / entry.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    ++files;
    if (entry.path().filename() == "summary.json") {
      nlohmann::json a = read_json(entry.path()), b = read_json(other);
      a["solver"].erase("solve_time_s"), b["solver"].erase("solve_time_s");
      EXPECT_EQ(a, b);
    } else {
      EXPECT_TRUE(slurp(entry.path()) == slurp(other)) << entry.path().filename() << " differs";
    }
  }
  EXPECT_GE(files, 7u);  // plan.csv, summary.json, achieved.csv, wheels.csv, feasibility.json, vehicle.json, figure
}

// Bad input found by fuzzing: each exits 2 with the file and field named (some
// exited 1 with an internal error, or were accepted).
TEST(Cli, FuzzFoundBadInputsExitWithTwoAndNameTheField) {
  const fs::path dir = scratch("fuzz_found");
  const std::string plan = (dir / "plan").string();
  ASSERT_EQ(run("-q plan --scenario s-bend --objective ma --weight 2 --out " + plan).code, 0);
  auto expect_bad = [](const Result& r, const std::string& needle) {
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(needle), std::string::npos) << r.out;
  };
  // A plan.csv with a repeated waypoint (was an internal error in the path code).
  const fs::path repeated = dir / "repeated";
  fs::create_directories(repeated);
  std::string csv = slurp(fs::path(plan) / "plan.csv");
  {
    std::istringstream in(csv);
    std::string header, first, second, rest, line;
    std::getline(in, header), std::getline(in, first), std::getline(in, second);
    while (std::getline(in, line)) rest += line + "\n";
    // Row 2 keeps row 1's x, y but a later time.
    std::vector<std::string> a, b;
    for (std::istringstream s1(first); std::getline(s1, line, ',');) a.push_back(line);
    for (std::istringstream s2(second); std::getline(s2, line, ',');) b.push_back(line);
    b[3] = a[3], b[4] = a[4];
    std::string joined;
    for (std::size_t i = 0; i < b.size(); ++i) joined += (i ? "," : "") + b[i];
    write(repeated / "plan.csv", header + "\n" + first + "\n" + joined + "\n" + rest);
  }
  fs::copy_file(fs::path(plan) / "summary.json", repeated / "summary.json");
  expect_bad(run("-q track --plan " + repeated.string()), "repeats the previous waypoint");
  // summary.json with a number where the scenario's name belongs (was an uncaught type error).
  const fs::path typed = dir / "typed";
  fs::create_directories(typed);
  fs::copy_file(fs::path(plan) / "plan.csv", typed / "plan.csv");
  nlohmann::json summary = read_json(fs::path(plan) / "summary.json");
  summary["scenario"] = 5;
  write(typed / "summary.json", summary.dump());
  expect_bad(run("-q track --plan " + typed.string()), "scenario");
  // A directory as --scenario (was reported as malformed JSON).
  expect_bad(run("-q plan --scenario " + dir.string() + " --weight 1 --out " + (dir / "x").string()), "is a directory");
  // evaluate against a directory that is not a sweep: nothing written (reconstructed.csv was).
  ASSERT_EQ(run("-q track --plan " + plan).code, 0);
  ASSERT_EQ(run("-q synth-log --run " + plan + " --out " + (dir / "log.csv").string()).code, 0);
  const fs::path eval = dir / "eval";
  expect_bad(
      run("-q evaluate --log " + (dir / "log.csv").string() + " --compare " + dir.string() + " --out " + eval.string()),
      "");
  EXPECT_FALSE(fs::exists(eval / "reconstructed.csv"));
  // plot onto a directory named like the figure: an error, and no temporary left.
  fs::create_directories(fs::path(plan) / "figure_motion.png" / "inner");
  const Result blocked = run("-q plot --run " + plan + " --format png");
  EXPECT_EQ(blocked.code, 2) << blocked.out;
  for (const auto& entry : fs::directory_iterator(plan))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  // A shard with trailing text (was read as 0/1).
  write(dir / "sweep.json", R"({"scenarios": ["s-bend"], "objectives": ["ma"], "weights": [2]})");
  expect_bad(
      run("-q sweep --config " + (dir / "sweep.json").string() + " --shard 0/1/2 --out " + (dir / "sw").string()),
      "shard");
  // Sweep configs are checked whole before any run: unknown scenarios, objectives
  // and vehicles name the config field (they used to fail per run and exit 0).
  const std::pair<const char*, const char*> configs[] = {
      {R"({"runs": [{"scenario": "no-such-road", "objective": "ms", "weight": 1}]})",
       "runs[0].scenario = no-such-road"},
      {R"({"runs": [{"scenario": "s-bend", "objective": "zz", "weight": 1}]})", "runs[0].objective = zz"},
      {R"({"scenarios": ["s-bend", "no-such-road"], "weights": [1]})", "scenarios = no-such-road"},
      {R"({"scenarios": ["s-bend"], "weights": [1], "track": {"vehicles": [{"name": "x", "mass": -1}]}})",
       "mass = -1"}};
  for (const auto& [config, needle] : configs) {
    write(dir / "bad_sweep.json", config);
    expect_bad(run("-q sweep --config " + (dir / "bad_sweep.json").string() + " --out " + (dir / "badsw").string()),
               needle);
    EXPECT_FALSE(fs::exists(dir / "badsw" / "runs")) << config;
  }
  // A scenario far from the origin (doubles lose the millimetre; plan.csv would not read back).
  nlohmann::json far = read_json(fs::path(CALMRIDE_SOURCE_DIR) / "scenarios" / "data" / "s-bend.json");
  far["start"]["x"] = 1e15;
  write(dir / "far.json", far.dump());
  expect_bad(run("-q plan --scenario " + (dir / "far.json").string() + " --weight 1 --out " + (dir / "far").string()),
             "start.x");
  // A run whose scenario file moved: summary.json's scenario_source is named, not --scenario.
  const fs::path moved = dir / "moved";
  fs::create_directories(moved);
  fs::copy_file(fs::path(plan) / "plan.csv", moved / "plan.csv");
  summary = read_json(fs::path(plan) / "summary.json");
  summary["scenario_source"] = (dir / "gone.json").string();
  write(moved / "summary.json", summary.dump());
  expect_bad(run("-q track --plan " + moved.string()), "summary.json: scenario_source");
  // A frames directory holding a directory where a frame goes: bad input, nothing left behind.
  const fs::path frames = dir / "frames";
  fs::create_directories(frames / "frame_000002.png");
  expect_bad(
      run("-q render --run " + plan + " --frames-dir " + frames.string() + " --width 64 --height 64 --fps 2 --end 1"),
      "frame_000002.png");
  EXPECT_EQ(std::distance(fs::directory_iterator(frames), fs::directory_iterator()), 1);
  // Options that would be silently ignored, and a run compared with itself.
  expect_bad(run("-q plan --scenario s-bend --weight 1 --tp 3 --out " + (dir / "tp").string()), "--mode rh");
  EXPECT_FALSE(fs::exists(dir / "tp"));
  expect_bad(run("-q plot --run " + plan + " --compare " + plan + "/"), "compared with itself");
}

// Every command line of README's Quick start runs as written (relative paths:
// out/ in a scratch directory, examples/ from the repository) and exits 0.
TEST(Cli, ReadmeQuickStartRunsAsWritten) {
  std::istringstream readme(slurp(fs::path(CALMRIDE_SOURCE_DIR) / "README.md"));
  const fs::path dir = scratch("readme");
  bool in_quick_start = false, in_code = false;
  int commands = 0;
  for (std::string line; std::getline(readme, line);) {
    if (line.rfind("## ", 0) == 0) in_quick_start = line == "## Quick start";
    if (!in_quick_start) continue;
    if (line.rfind("```", 0) == 0) {
      in_code = !in_code;
      continue;
    }
    if (!in_code || line.empty()) continue;
    std::vector<std::string> words = calmride::test::split_words(line.substr(0, line.find('#')));
    ASSERT_EQ(words.at(0), "build/calmride") << line;
    words[0] = CALMRIDE_BIN;
    for (std::string& w : words)
      if (w.rfind("out/", 0) == 0)
        w = (dir / w).string();
      else if (w.rfind("examples/", 0) == 0)
        w = (fs::path(CALMRIDE_SOURCE_DIR) / w).string();
    const Result r =
        calmride::test::run_program(words, 600.0);  // generous: the sanitizer build is several times slower
    EXPECT_EQ(r.code, 0) << line << "\n" << r.out;
    ++commands;
  }
  EXPECT_GE(commands, 10);
  EXPECT_TRUE(fs::exists(dir / "out" / "ms69.mp4"));
  EXPECT_TRUE(fs::exists(dir / "out" / "ms69" / "figure_compare.pdf"));
}

// The built-in OpenDRIVE road through the whole pipeline: plan, track on its 3D surface, a 2 s video.
TEST(Cli, OpenDriveRoadThroughThePipeline) {
  const fs::path dir = scratch("opendrive_pipeline");
  ASSERT_EQ(run("-q plan --scenario exit-ramp --objective ms --weight 5 --out " + dir.string()).code, 0);
  const Result track = run("-q track --plan " + dir.string());
  ASSERT_EQ(track.code, 0) << track.out;
  EXPECT_NE(track.out.find("completed"), std::string::npos) << track.out;
  const nlohmann::json f = nlohmann::json::parse(slurp(dir / "feasibility.json"));
  EXPECT_NEAR(f["planned_limits"]["max_grade"].get<double>(), 0.05, 0.011);  // the ramp's 4 % plus the banking's rise
  EXPECT_NEAR(f["planned_limits"]["max_bank_rad"].get<double>(), 0.06, 1e-6);
  EXPECT_GT(f["closed_loop"]["peak_vertical_accel"].get<double>(), 0.0);
  // The car went down the ramp and up the rural road: its lowest CoG height is about 7 m below the start.
  std::ifstream achieved(dir / "achieved.csv");
  std::string line;
  std::getline(achieved, line);
  double z_min = 1e9, z_start = 0.0;
  const std::size_t z_column = [&] {
    std::size_t col = 0, pos = 0;
    for (std::size_t next; (next = line.find(',', pos)) != std::string::npos && line.substr(pos, next - pos) != "z";
         pos = next + 1)
      ++col;
    return col;
  }();
  for (bool first = true; std::getline(achieved, line); first = false) {
    std::stringstream row(line);
    std::string cell;
    for (std::size_t c = 0; c <= z_column; ++c) std::getline(row, cell, ',');
    const double z = std::stod(cell);
    if (first) z_start = z;
    z_min = std::min(z_min, z);
  }
  EXPECT_NEAR(z_start - z_min, 7.2, 0.3);
  const Result video = run("-q render --run " + dir.string() + " --out " + (dir / "v.mp4").string() +
                           " --width 320 --height 180 --fps 5 --start 0 --end 2");
  EXPECT_EQ(video.code, 0) << video.out;
  EXPECT_TRUE(fs::exists(dir / "v.mp4"));
}

TEST(Cli, OpenDriveFileDirectlyWithRoadAndLane) {
  const std::string xodr = std::string(CALMRIDE_SOURCE_DIR) + "/scenarios/data/exit-ramp.xodr";
  const Result list = run("scenarios --file " + xodr);
  ASSERT_EQ(list.code, 0) << list.out;
  for (const char* text : {"exit ramp", "rural road", "-2 driving", "100"})
    EXPECT_NE(list.out.find(text), std::string::npos) << text << list.out;
  // Default: road 1, lane -1, straight on through the junction (the only link of lane -1).
  const Result straight = run("route --scenario " + xodr);
  ASSERT_EQ(straight.code, 0) << straight.out;
  EXPECT_NE(straight.out.find("roads 1, 10, 3, lane -1"), std::string::npos) << straight.out;
  EXPECT_NE(straight.out.find("460.0 m"), std::string::npos) << straight.out;
  const Result exit = run("route --scenario " + xodr + " --road 1,4,5 --lane -2");
  ASSERT_EQ(exit.code, 0) << exit.out;
  EXPECT_NE(exit.out.find("roads 1, 11, 4, 5, lane -2"), std::string::npos) << exit.out;
  // The selection is kept with the plan, so track reloads the same route.
  const fs::path dir = scratch("opendrive_direct");
  ASSERT_EQ(
      run("-q plan --scenario " + xodr + " --road 1,4,5 --lane -2 --objective ma --weight 5 --out " + dir.string())
          .code,
      0);
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "summary.json"));
  EXPECT_EQ(summary["scenario_source"], xodr + "#road=1,4,5&lane=-2");
  EXPECT_EQ(run("-q track --plan " + dir.string()).code, 0);
  // Bad selections: exit 2 naming the file and the element.
  const Result no_road = run("route --scenario " + xodr + " --road 1,99");
  EXPECT_EQ(no_road.code, 2);
  EXPECT_NE(no_road.out.find("99"), std::string::npos) << no_road.out;
  const Result no_lane = run("route --scenario " + xodr + " --lane -7");
  EXPECT_EQ(no_lane.code, 2);
  EXPECT_NE(no_lane.out.find("lane"), std::string::npos) << no_lane.out;
  EXPECT_EQ(run("route --scenario s-bend --lane -1").code, 2);  // not an OpenDRIVE road
  // The main job on another road needs its own weight or travel time.
  const fs::path runs = scratch("opendrive_run");
  const Result run_needs_weight = run("run --scenario " + xodr + " --no-video --out-root " + runs.string());
  EXPECT_EQ(run_needs_weight.code, 2);
  EXPECT_NE(run_needs_weight.out.find("--weight/--target-time"), std::string::npos) << run_needs_weight.out;
  const Result main_job =
      run("-q run --scenario " + xodr + " --road 1,4,5 --lane -2 --weight 5 --no-video --out-root " + runs.string());
  EXPECT_EQ(main_job.code, 0) << main_job.out;
  EXPECT_TRUE(fs::exists(runs / "exit-ramp-ms-integral-W5" / "feasibility.json"));
  const fs::path bad = scratch("opendrive_bad") / "bad.xodr";
  write(bad, "<OpenDRIVE><road id=\"1\" length=\"10\"><planView>");
  const Result malformed = run("route --scenario " + bad.string());
  EXPECT_EQ(malformed.code, 2);
  EXPECT_NE(malformed.out.find("bad.xodr"), std::string::npos) << malformed.out;
  EXPECT_NE(malformed.out.find("malformed XML"), std::string::npos) << malformed.out;
}

// A JSON scenario that takes its road from an OpenDRIVE file next to it.
TEST(Cli, JsonScenarioWithAnOpenDriveRoad) {
  const fs::path dir = scratch("opendrive_json");
  fs::copy_file(std::string(CALMRIDE_SOURCE_DIR) + "/scenarios/data/exit-ramp.xodr", dir / "town.xodr",
                fs::copy_options::overwrite_existing);
  write(dir / "trip.json", R"({"name": "trip", "opendrive": {"file": "town.xodr", "roads": ["1", "4"], "lane": -2},
    "station_spacing": 2.0, "initial_speed_kmh": 80, "speed_limit_kmh": 90})");
  const Result r = run("route --scenario " + (dir / "trip.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("roads 1, 11, 4"), std::string::npos) << r.out;
  write(dir / "missing.json",
        R"({"name": "m", "opendrive": {"file": "nowhere.xodr"}, "station_spacing": 2.0, "initial_speed_kmh": 80})");
  const Result m = run("route --scenario " + (dir / "missing.json").string());
  EXPECT_EQ(m.code, 2);
  EXPECT_NE(m.out.find("opendrive.file"), std::string::npos) << m.out;
}

// Sweep run lists take an OpenDRIVE road with "road" and "lane"; a bad lane is the config's error.
TEST(Cli, SweepRunsOnAnOpenDriveRoad) {
  const fs::path dir = scratch("sweep_opendrive");
  const std::string xodr = std::string(CALMRIDE_SOURCE_DIR) + "/scenarios/data/exit-ramp.xodr";
  write(dir / "study.json",
        R"({"runs": [{"scenario": ")" + xodr + R"(", "road": "1,4,5", "lane": -2, "objective": "ma", "weight": 5},
                                         {"scenario": "exit-ramp", "objective": "ma", "weight": 5}]})");
  const Result r = run("-q sweep --config " + (dir / "study.json").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string results = slurp(dir / "out" / "results.csv");
  EXPECT_NE(results.find("exit-ramp.xodr#road=1,4,5&lane=-2"), std::string::npos) << results;
  // Both ran: the bare file starts at its speed limit with a free end, the built-in at 90 km/h to 60 km/h.
  std::size_t ok = 0;
  for (std::size_t at = results.find("\"ok\""); at != std::string::npos; at = results.find("\"ok\"", at + 1)) ++ok;
  EXPECT_EQ(ok, 2u) << results;
  write(dir / "bad.json", R"({"runs": [{"scenario": ")" + xodr + R"(", "lane": -9, "weight": 5}]})");
  const Result bad = run("sweep --config " + (dir / "bad.json").string() + " --out " + (dir / "bad").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("lane"), std::string::npos) << bad.out;
}

TEST(Cli, DriveReplansFromTheCarAndWritesARunDirectory) {
  const fs::path dir = scratch("drive");
  const Result r =
      run("-q drive --scenario urban-corner --objective ms --weight 3 --controller lqr --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("re-plans"), std::string::npos) << r.out;
  for (const char* file : {"plan.csv", "achieved.csv", "wheels.csv", "feasibility.json", "replans.csv", "summary.json"})
    EXPECT_TRUE(fs::exists(dir / file)) << file;
  EXPECT_EQ(run("-q plot --run " + dir.string()).code, 0);  // a run directory like any other
  const Result no_weight = run("drive --scenario urban-corner --out " + (dir / "x").string());
  EXPECT_EQ(no_weight.code, 2);  // app::validate's rule, named by the flags
  EXPECT_NE(no_weight.out.find("--weight/--target-time"), std::string::npos) << no_weight.out;
  EXPECT_FALSE(fs::exists(dir / "x"));
  EXPECT_EQ(run("drive --scenario urban-corner --weight 1 --planner mine --out " + (dir / "x").string()).code, 2);
  EXPECT_EQ(run("drive --scenario urban-corner --weight 1 --ts 0.3 --tp 1 --out " + (dir / "x").string()).code,
            2);  // Np not whole
  write(dir / "noise.json", R"({"estimation": {"position_noise": 0.02, "latency": 0.05}})");
  EXPECT_EQ(run("-q drive --scenario urban-corner --weight 3 --disturbances " + (dir / "noise.json").string() +
                " --seed 4 --out " + (dir / "noisy").string())
                .code,
            0);
  write(dir / "bad.json", R"({"estimation": {"latncy": 0.05}})");
  const Result bad = run("drive --scenario urban-corner --weight 3 --disturbances " + (dir / "bad.json").string() +
                         " --out " + (dir / "y").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("latncy"), std::string::npos) << bad.out;
  // The file that is wrong is named: one holding null (was taken as none), and a speed
  // limit the start contradicts (was reported against the built-in scenario).
  write(dir / "null.json", "null");
  write(dir / "slow.json", R"({"speed_limits": [{"s_start": 0, "s_end": 50, "v_max_kmh": 10}]})");
  for (const std::string file : {"null.json", "slow.json"}) {
    const Result refused = run("drive --scenario urban-corner --weight 3 --disturbances " + (dir / file).string() +
                               " --out " + (dir / "z").string());
    EXPECT_EQ(refused.code, 2) << file;
    EXPECT_NE(refused.out.find(file), std::string::npos) << refused.out;
    EXPECT_EQ(refused.out.find("built-in"), std::string::npos) << refused.out;
    EXPECT_FALSE(fs::exists(dir / "z"));
  }
}

TEST(Cli, DriveWithAnExternalPlannerAndItsFailures) {
  const fs::path dir = scratch("drive-external");
  // The planner command is one argument: a shell command line of its own.
  const auto drive = [&](const std::string& command, const std::string& more) {
    std::vector<std::string> argv = calmride::test::split_words("-q drive --scenario s-bend " + more);
    argv.insert(argv.begin(), CALMRIDE_BIN);
    argv.push_back("--planner-cmd");
    argv.push_back(command);
    return calmride::test::run_program(argv);
  };
  const std::string source(CALMRIDE_SOURCE_DIR);
  const Result r = drive("python3 " + source + "/examples/planners/lane_centre.py",
                         "--replan-period 0.1 --keep-plans --out " + (dir / "ok").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir / "ok" / "plans" / "index.csv"));
  EXPECT_TRUE(fs::exists(dir / "ok" / "plans" / "0000.csv"));
  EXPECT_EQ(run("-q render --run " + (dir / "ok").string() + " --frames-dir " + (dir / "frames").string() +
                " --start 3 --end 3.05 --width 320 --height 180")
                .code,
            0);
  EXPECT_NE(r.out.find("re-plans"), std::string::npos) << r.out;
  EXPECT_EQ(run("-q plot --run " + (dir / "ok").string()).code, 0);
  // A planner that crashes: exit 1 after the misses, a clear message, no run directory.
  const Result crashed = drive("python3 " + source + "/tests/planners/misbehaving.py --crash-at 5",
                               "--max-misses 2 --out " + (dir / "crash").string());
  EXPECT_EQ(crashed.code, 1) << crashed.out;
  EXPECT_NE(crashed.out.find("2 unusable answers in a row"), std::string::npos) << crashed.out;
  EXPECT_FALSE(fs::exists(dir / "crash"));
  EXPECT_EQ(drive("true", "--planner rh --out " + (dir / "x").string()).code, 2);  // both planners
  EXPECT_EQ(drive("true", "--replan-period 0 --out " + (dir / "x").string()).code, 2);
  EXPECT_NE(run("drive --help").out.find("--planner-cmd"), std::string::npos);
}

// The verdict is physics: the paper's route, MA plans around this car's limit
// (the continuous path's quasi-steady friction use crosses 1 near 58.7 s, the
// 0.95 of the verdict near 59.3 s; docs/RESULTS.md). Both vehicle models give
// the same verdict on each plan, and the same worst-wheel friction use within 0.02.
// A plan that exceeds the car says so (hardening round 4): a target time at the road's limit plans
// 54 m/s^2 on exit-ramp; summary.json's "warnings" and plan's output name it. A plain plan has none.
TEST(Cli, APlanBeyondTheCarWarns) {
  const fs::path dir = scratch("plan-warnings");
  const Result r = run("plan --scenario exit-ramp --objective ma --target-time 36 --out " + (dir / "fast").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json s = nlohmann::json::parse(slurp(dir / "fast" / "summary.json"));
  ASSERT_EQ(s["warnings"].size(), 2u) << s.dump();
  EXPECT_NE(s["warnings"][0].get<std::string>().find("x what friction allows"), std::string::npos);
  EXPECT_NE(s["warnings"][1].get<std::string>().find("of the fastest the speed limits allow"), std::string::npos);
  EXPECT_NE(r.out.find("warning       the planned peak acceleration"), std::string::npos) << r.out;
  ASSERT_EQ(run("-q plan --scenario exit-ramp --objective ma --weight 2 --out " + (dir / "calm").string()).code, 0);
  EXPECT_FALSE(nlohmann::json::parse(slurp(dir / "calm" / "summary.json")).contains("warnings"));
}

TEST(Cli, TargetTimeVerdictsAgreeOnBothModels) {
  const fs::path dir = scratch("verdict-sweep");
  for (const auto& [t, feasible] : {std::pair{"58", false}, std::pair{"60", true}}) {
    const fs::path plan = dir / (std::string("ma") + t);
    ASSERT_EQ(
        run("-q plan --scenario a12-exit --objective ma --target-time " + std::string(t) + " --out " + plan.string())
            .code,
        0);
    double use[2];
    for (int m = 0; m < 2; ++m) {
      const fs::path out = dir / (std::string(t) + (m ? "-raycast" : "-tire"));
      const Result r =
          run("-q track --plan " + plan.string() + " --model " + (m ? "raycast" : "tire") + " --out " + out.string());
      ASSERT_EQ(r.code, 0) << r.out;
      const nlohmann::json f = nlohmann::json::parse(slurp(out / "feasibility.json"));
      EXPECT_EQ(f["verdict"], feasible ? "feasible" : "infeasible") << t << " s, " << (m ? "raycast" : "tire") << "\n"
                                                                    << f["reasons"].dump();
      use[m] = f["closed_loop"]["max_friction_use"].get<double>();
      EXPECT_EQ(f["closed_loop"]["friction_use_measure"],
                "per wheel |(F_x, F_y)| / (mu F_z) at the contact, the largest of the four wheels");
      EXPECT_LE(f["closed_loop"]["peak_accel"].get<double>(), 1.02 * f["planned_limits"]["mu_g"].get<double>());
    }
    EXPECT_NEAR(use[0], use[1], 0.02) << t << " s";
  }
}

// "kinematics": "paper" reproduces the paper's formulation byte for byte: plans
// stored before the option existed (tests/data/paper-plans); the default
// (continuous kinematics with the jerk term) plans differently.
TEST(Cli, PaperKinematicsReproducesStoredPlans) {
  const fs::path dir = scratch("paper-plans"),
                 stored = fs::path(CALMRIDE_SOURCE_DIR) / "tests" / "data" / "paper-plans";
  write(dir / "paper.json", R"({"kinematics": "paper"})");
  for (const auto& [args, file] :
       {std::pair<std::string, std::string>{"", "s-bend-ms-w2-integral.csv"},
        std::pair<std::string, std::string>{" --mode rh --tp 3 --ts 0.5", "s-bend-ms-w2-rh-tp3-ts0.5.csv"}}) {
    for (const std::string& options : {std::string(""), " --options " + (dir / "paper.json").string()}) {
      const fs::path out = dir / (file + (options.empty() ? "-default" : "-paper"));
      // The stored plans are Ipopt's (the default solver then).
      const Result r = run("-q plan --scenario s-bend --objective ms --weight 2 --solver ipopt" + args + options +
                           " --out " + out.string());
      ASSERT_EQ(r.code, 0) << r.out;
      if (options.empty())
        EXPECT_NE(slurp(out / "plan.csv"), slurp(stored / file)) << file;
      else
        EXPECT_EQ(slurp(out / "plan.csv"), slurp(stored / file)) << file;
    }
  }
}

// The MPC on the paper's plans (a12-exit, 69 s, MS and MA, tire model): feasible,
// at most the LQR's lateral RMS error, the steering rate within the car's limit
// (no more than 0.2 % of the time saturated), every QP solved.
TEST(Cli, MpcTracksThePapersPlansAtLeastAsWellAsTheLqr) {
  const fs::path dir = scratch("mpc_a12");
  for (const char* objective : {"ms", "ma"}) {
    const fs::path plan = dir / objective;
    ASSERT_EQ(run("-q plan --scenario a12-exit --objective " + std::string(objective) + " --target-time 69 --out " +
                  plan.string())
                  .code,
              0);
    nlohmann::json loop[2];
    for (int i = 0; i < 2; ++i) {
      const fs::path out = plan / (i ? "mpc" : "lqr");
      const Result r =
          run("-q track --plan " + plan.string() + " --controller " + (i ? "mpc" : "lqr") + " --out " + out.string());
      ASSERT_EQ(r.code, 0) << r.out;
      const nlohmann::json f = nlohmann::json::parse(slurp(out / "feasibility.json"));
      EXPECT_EQ(f["verdict"], "feasible") << objective << " " << i << " " << f["reasons"].dump();
      loop[i] = f["closed_loop"];
    }
    EXPECT_LE(loop[1]["rms_lateral_error"].get<double>(), loop[0]["rms_lateral_error"].get<double>()) << objective;
    EXPECT_LE(loop[1]["saturation_fraction"]["steer_rate"].get<double>(), 0.002) << objective;
    const nlohmann::json& solves = loop[1]["controller_solves"];
    EXPECT_EQ(solves["fallbacks"], 0) << objective;
    EXPECT_GT(solves["solves"].get<int>(), 6000) << objective;  // every control step of the 69 s drive
    EXPECT_FALSE(loop[0].contains("controller_solves"));
  }
}

// tune --controller mpc: its default space (mpc.q_lateral x mpc.r_steer) on both
// methods; the gains it writes drive the MPC as track --gains.
TEST(Cli, TuneSearchesTheMpcsWeights) {
  const fs::path dir = scratch("tune_mpc");
  ASSERT_EQ(run("-q plan --scenario urban-corner --objective ma --weight 3 --out " + (dir / "plan").string()).code, 0);
  for (const char* method : {"grid", "nelder-mead"}) {
    const fs::path out = dir / method;
    const Result r = run("-q tune --plan " + (dir / "plan").string() + " --controller mpc --method " + method +
                         " --max-evaluations 12 --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("mpc.q_lateral"), std::string::npos) << r.out;
    const nlohmann::json gains = nlohmann::json::parse(slurp(out / "gains.json"));
    EXPECT_TRUE(gains["mpc"].contains("r_steer")) << gains.dump();
    const Result track = run("-q track --plan " + (dir / "plan").string() + " --controller mpc --gains " +
                             (out / "gains.json").string() + " --out " + (out / "tracked").string());
    EXPECT_EQ(track.code, 0) << track.out;
  }
  const std::string grid = slurp(dir / "grid" / "tune.csv");
  EXPECT_EQ(std::count(grid.begin(), grid.end(), '\n'), 1 + 1 + 8 * 5);  // header, the defaults, the 8 x 5 grid
}

// Issue 34 item 13 through a command: links planted at the names `route` writes
// (and at the old temporaries' names) never make it write elsewhere.
TEST(Cli, PlantedSymlinksInTheOutputDirectoryAreNotFollowed) {
  const fs::path dir = scratch("planted"), victim = scratch("planted_victim") / "precious.txt";
  fs::create_directories(dir);
  write(victim, "precious");
  for (const char* name : {"route.csv", "figure_route.png", ".route.csv.tmp", ".figure_route.png.tmp"})
    fs::create_symlink(victim, dir / name);
  const Result r = run("-q route --scenario s-bend --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(slurp(victim), "precious");
  for (const char* name : {"route.csv", "figure_route.png"})
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(dir / name))) << name;
}

// Issue 34 items 1 and 4: a re-plan period below the log's 10 ms, a start
// timeout or deadline that overflow a clock, and a NaN deadline are bad input
// (exit 2 naming the flag), not a crash.
TEST(Cli, DriveTimingOptionsOutsideTheirRangesAreBadInput) {
  const fs::path out = scratch("drive_ranges") / "x";
  for (const auto& [flags, flag] :
       std::vector<std::pair<std::string, std::string>>{{"--planner-cmd true --replan-period 1e-4", "--replan-period"},
                                                        {"--planner-cmd true --start-timeout 1e10", "--start-timeout"},
                                                        {"--weight 1 --deadline-ms 1e300", "--deadline-ms"},
                                                        {"--weight 1 --deadline-ms nan", "--deadline-ms"}}) {
    const Result r = run("drive --scenario s-bend " + flags + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << flags << ": " << r.out;
    EXPECT_NE(r.out.find(flag + " = "), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out));
  }
}

// Issue 34 items 11 and 20: a device or a FIFO given as a file is exit 2 at once
// (it grew memory without bound, or blocked forever), and an XML file given as
// a JSON scenario says which formats there are.
TEST(Cli, NonRegularAndMisnamedInputFilesAreBadInput) {
  const fs::path dir = scratch("input_files");
  const std::string fifo = (dir / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& args :
       {std::string("--scenario /dev/zero --weight 1"), std::string("--scenario s-bend --weight 1 --options /dev/zero"),
        "--scenario " + fifo + " --weight 1"}) {
    const Result r = run("plan " + args + " --out " + (dir / "x").string());
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find("is not a regular file"), std::string::npos) << r.out;
  }
  // A road file's format comes from its root element, not its name: an XML file was
  // reported as malformed JSON. OpenDRIVE is read (this one has no road), so is
  // CommonRoad (this one has no version), and any other XML is told which formats are accepted.
  write(dir / "road.xml", "<?xml version=\"1.0\"?>\n<OpenDRIVE/>\n");
  write(dir / "cr.json", "\xEF\xBB\xBF<?xml version=\"1.0\"?>\n<!-- a comment -->\n<commonRoad timeStepSize=\"0.1\"/>");
  write(dir / "pic.xml", "<svg/>");
  for (const auto& [file, message] :
       {std::pair<std::string, std::string>{"road.xml", "OpenDRIVE: has no road"},
        {"cr.json", "commonRoad@commonRoadVersion = \"\": calmride reads CommonRoad 2018b and 2020a"},
        {"pic.xml", "<svg>: is the root of an XML file no road format has; calmride reads"}}) {
    const Result xml = run("plan --scenario " + (dir / file).string() + " --weight 1 --out " + (dir / "x").string());
    EXPECT_EQ(xml.code, 2) << file;
    EXPECT_NE(xml.out.find(message), std::string::npos) << xml.out;
  }
}

namespace {
std::vector<std::string> split_commas(const std::string& line) {  // plan.csv: plain numbers, no quoting
  std::vector<std::string> out;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) out.push_back(cell);
  return out;
}

// plan.csv's columns t, x, y (and v) as a trajectory CSV, with `edit` applied to the rows.
// The columns of a plan.csv as a trajectory CSV.
void write_plan_columns(const fs::path& plan_csv, const fs::path& out, const std::vector<std::string>& columns,
                        const std::function<void(std::vector<std::vector<std::string>>&)>& edit = {}) {
  std::ifstream in(plan_csv);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split_commas(line);
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split_commas(line);
    rows.emplace_back();
    for (const std::string& c : columns) rows.back().push_back(f[column(c)]);
  }
  if (edit) edit(rows);
  std::ofstream os(out);
  for (std::size_t i = 0; i < columns.size(); ++i) os << (i ? "," : "") << columns[i];
  os << "\n";
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << r[i];
    os << "\n";
  }
}

void write_trajectory(const fs::path& plan_csv, const fs::path& out, bool with_speed,
                      const std::function<void(std::vector<std::vector<std::string>>&)>& edit = {}) {
  write_plan_columns(
      plan_csv, out,
      with_speed ? std::vector<std::string>{"t", "x", "y", "v"} : std::vector<std::string>{"t", "x", "y"}, edit);
}

// The number after `label` in `text`.
double number_after(const std::string& text, const std::string& label) {
  const std::size_t at = text.find(label);
  return at == std::string::npos ? NAN : std::stod(text.substr(at + label.size()));
}
}  // namespace

// A trajectory with ax, ay: the file's accelerations against those of its path and
// speeds. calmride's own plan's agree; doubling the lateral ones shows.
TEST(Cli, ATrajectorysStatedAccelerationsAreCheckedAgainstItsPath) {
  const fs::path dir = scratch("trajectory_accel");
  ASSERT_EQ(run("plan --scenario a12-exit --objective ma --target-time 62 --out " + (dir / "plan").string()).code, 0);
  const std::vector<std::string> columns{"t", "x", "y", "v", "ax", "ay"};
  write_plan_columns(dir / "plan" / "plan.csv", dir / "own.csv", columns);
  write_plan_columns(dir / "plan" / "plan.csv", dir / "doubled.csv", columns, [](auto& rows) {
    for (auto& r : rows) r[5] = std::to_string(2.0 * std::stod(r[5]));
  });
  const std::string label = "accelerations the file's ax, ay against its path's and speeds': RMS ";
  const Result own =
      run("track --trajectory " + (dir / "own.csv").string() + " --scenario a12-exit --out " + (dir / "own").string());
  ASSERT_EQ(own.code, 0) << own.out;
  const Result doubled = run("track --trajectory " + (dir / "doubled.csv").string() + " --scenario a12-exit --out " +
                             (dir / "doubled").string());
  ASSERT_EQ(doubled.code, 0) << doubled.out;
  EXPECT_LT(number_after(own.out, label), 0.05) << own.out;
  const nlohmann::json check = nlohmann::json::parse(slurp(dir / "doubled" / "trajectory.json"));
  EXPECT_NEAR(check["accelerations"]["rms_disagreement_mps2"].get<double>(), number_after(doubled.out, label), 0.005);
  EXPECT_EQ(check["points"], 461);
  EXPECT_GT(number_after(doubled.out, label), 0.3) << doubled.out;
  std::printf("own plan: RMS %.3f m/s^2; lateral doubled: RMS %.3f m/s^2\n", number_after(own.out, label),
              number_after(doubled.out, label));
  write_plan_columns(dir / "plan" / "plan.csv", dir / "ax.csv", {"t", "x", "y", "ax"});
  const Result lone =
      run("track --trajectory " + (dir / "ax.csv").string() + " --scenario a12-exit --out " + (dir / "lone").string());
  EXPECT_EQ(lone.code, 2);
  EXPECT_NE(lone.out.find("header = ax: give ax and ay together"), std::string::npos) << lone.out;
}

// Another planner's trajectory, here calmride's own plan written as t,x,y,v (and as
// t,x,y alone), tracked with --trajectory --scenario: the same verdict as tracking the
// plan, and a planned D_MA within 3 % of the plan's (the trajectory is scored with
// the polyline kinematics a file can claim, the plan with its continuous path).
TEST(Cli, TrackedTrajectoryOfAPlanGivesItsVerdictAndComfort) {
  const fs::path dir = scratch("trajectory");
  ASSERT_EQ(run("plan --scenario a12-exit --objective ma --target-time 62 --out " + (dir / "plan").string()).code, 0);
  const Result tracked = run("track --plan " + (dir / "plan").string() + " --out " + (dir / "plan_tracked").string());
  ASSERT_EQ(tracked.code, 0) << tracked.out;
  const auto json_of = [](const fs::path& p) { return nlohmann::json::parse(slurp(p)); };
  const double d_ma = json_of(dir / "plan" / "summary.json")["d_ma"];
  const std::string verdict = json_of(dir / "plan_tracked" / "feasibility.json")["verdict"];
  for (const bool with_speed : {true, false}) {
    const fs::path csv = dir / (with_speed ? "txyv.csv" : "txy.csv"), out = dir / (with_speed ? "txyv" : "txy");
    write_trajectory(dir / "plan" / "plan.csv", csv, with_speed);
    const Result r = run("track --trajectory " + csv.string() + " --scenario a12-exit --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find(with_speed ? "speeds given" : "speeds from positions"), std::string::npos) << r.out;
    EXPECT_EQ(json_of(out / "feasibility.json")["verdict"], verdict);
    const nlohmann::json summary = json_of(out / "summary.json");
    EXPECT_NEAR(summary["d_ma"].get<double>(), d_ma, 0.03 * d_ma);
    EXPECT_EQ(summary["mode"], "external");
    EXPECT_TRUE(fs::exists(out / "achieved.csv"));
    // The run directory is a run like any other: render and plot take it.
    EXPECT_EQ(run("plot --run " + out.string()).code, 0);
  }
}

// Without --scenario the trajectory drives a lane of its own, written as lane.csv
// (which route and render take as a scenario): the plan's verdict and D_MA within 3 %.
TEST(Cli, ATrajectoryWithoutARoadDrivesALaneThroughItsPoints) {
  const fs::path dir = scratch("ownlane");
  ASSERT_EQ(run("plan --scenario a12-exit --objective ma --target-time 62 --out " + (dir / "plan").string()).code, 0);
  ASSERT_EQ(run("track --plan " + (dir / "plan").string() + " --out " + (dir / "tracked").string()).code, 0);
  write_trajectory(dir / "plan" / "plan.csv", dir / "t.csv", true);
  const Result r = run("track --trajectory " + (dir / "t.csv").string() + " --out " + (dir / "own").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto json_of = [](const fs::path& p) { return nlohmann::json::parse(slurp(p)); };
  EXPECT_EQ(json_of(dir / "own" / "feasibility.json")["verdict"],
            json_of(dir / "tracked" / "feasibility.json")["verdict"]);
  const double d_ma = json_of(dir / "plan" / "summary.json")["d_ma"];
  EXPECT_NEAR(json_of(dir / "own" / "summary.json")["d_ma"].get<double>(), d_ma, 0.03 * d_ma);
  EXPECT_EQ(json_of(dir / "own" / "summary.json")["scenario_source"], fs::absolute(dir / "own" / "lane.csv").string());
  EXPECT_EQ(slurp(dir / "own" / "lane.csv").substr(0, 11), "x,y,v_max\n0");
  EXPECT_EQ(run("route --scenario " + (dir / "own" / "lane.csv").string()).code, 0);
  EXPECT_EQ(run("plot --run " + (dir / "own").string()).code, 0);
}

// Times running backwards, NaN, one row, a point far off the road: exit 2 naming
// the file, the row and the column, and no run directory is left behind.
TEST(Cli, BadTrajectoriesNameFileRowAndColumnAndWriteNothing) {
  const fs::path dir = scratch("badtrajectory");
  ASSERT_EQ(run("plan --scenario a12-exit --objective ma --target-time 62 --out " + (dir / "plan").string()).code, 0);
  using Rows = std::vector<std::vector<std::string>>;
  const std::vector<std::tuple<std::string, std::function<void(Rows&)>, std::string>> cases{
      {"back", [](Rows& r) { r[10][0] = r[8][0]; }, "back.csv: row 12, column t = "},
      {"nan", [](Rows& r) { r[20][1] = "nan"; }, "nan.csv: row 22, column x = nan"},
      {"one", [](Rows& r) { r.resize(1); }, "one.csv: rows = 1: a trajectory needs at least 2 points"},
      {"far", [](Rows& r) { r[30][1] = std::to_string(std::stod(r[30][1]) + 40.0); }, "far.csv: row 32, column x = "},
  };
  for (const auto& [name, edit, message] : cases) {
    write_trajectory(dir / "plan" / "plan.csv", dir / (name + ".csv"), true, edit);
    const Result r = run("track --trajectory " + (dir / (name + ".csv")).string() + " --scenario a12-exit --out " +
                         (dir / name).string());
    EXPECT_EQ(r.code, 2) << name << ": " << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / name)) << name;
  }
  const Result own_lane = run("track --trajectory " + (dir / "back.csv").string() + " --out " + (dir / "x").string());
  EXPECT_EQ(own_lane.code, 2);  // on a lane of its own too, and without leaving lane.csv behind
  EXPECT_NE(own_lane.out.find("back.csv: row 12, column t = "), std::string::npos) << own_lane.out;
  EXPECT_FALSE(fs::exists(dir / "x"));
  EXPECT_EQ(run("track --out " + (dir / "x").string()).code, 2);  // neither --plan nor --trajectory
}

// CommonRoad: scenarios --file lists lanelets and planning problems; a real urban
// chain (--lanelet) and the example's planning problem are planned, tracked and
// rendered; bad selections exit 2 naming the file and the id.
TEST(Cli, CommonRoadScenariosAreListedPlannedTrackedAndRendered) {
  const fs::path dir = scratch("commonroad");
  const std::string lanker = std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/USA_Lanker-1_1_T-1.xml";
  const std::string example = std::string(CALMRIDE_SOURCE_DIR) + "/examples/commonroad/ZAM_Calmride-1_1_T-1.xml";
  const Result list = run("scenarios --file " + example);
  ASSERT_EQ(list.code, 0) << list.out;
  for (const char* part : {"lanelets      4, planning problems 1, obstacles 2", "100         60.0      101",
                           "planning problem 1: start (10.00, -0.30) m, orientation 0.020 rad, 12.00 m/s"})
    EXPECT_NE(list.out.find(part), std::string::npos) << part << "\n" << list.out;
  const std::string chain = " --lanelet 3419,3432,3440,3667,3666,3489";
  const Result plan =
      run("plan --scenario " + lanker + chain + " --objective ma --weight 1 --out " + (dir / "lanker").string());
  ASSERT_EQ(plan.code, 0) << plan.out;
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "lanker" / "summary.json"))["scenario_source"],
            fs::absolute(lanker).string() + "#lanelet=3419,3432,3440,3667,3666,3489");
  ASSERT_EQ(run("track --plan " + (dir / "lanker").string()).code, 0);
  EXPECT_TRUE(fs::exists(dir / "lanker" / "feasibility.json"));
  const Result frames = run("-q render --run " + (dir / "lanker").string() + " --frames-dir " +
                            (dir / "frames").string() + " --width 160 --height 90 --start 4 --end 4");
  ASSERT_EQ(frames.code, 0) << frames.out;
  EXPECT_TRUE(fs::exists(dir / "frames" / "frame_000001.png"));
  const Result problem =
      run("plan --scenario " + example + " --planning-problem 1 --weight 1 --out " + (dir / "zam").string());
  ASSERT_EQ(problem.code, 0) << problem.out;
  EXPECT_NE(problem.out.find("ZAM_Calmride-1_1_T-1"), std::string::npos);
  // A wider band smooths the turn the points draw coarsely; the reference records it.
  const auto min_radius = [](const std::string& out) {
    const std::size_t at = out.find("min radius");
    return at == std::string::npos ? NAN : std::stod(out.substr(at + 10));
  };
  const Result narrow = run("route --scenario " + lanker + chain);
  const Result wide = run("route --scenario " + lanker + chain + " --centre-band 0.15");
  ASSERT_EQ(wide.code, 0) << wide.out;
  EXPECT_GT(min_radius(wide.out), 1.2 * min_radius(narrow.out)) << narrow.out << wide.out;
  std::printf("Lanker's left turn: min radius %.1f m (band 3 cm), %.1f m (15 cm)\n", min_radius(narrow.out),
              min_radius(wide.out));
  ASSERT_EQ(run("plan --scenario " + lanker + chain + " --centre-band 0.15 --objective ma --weight 1 --out " +
                (dir / "wide").string())
                .code,
            0);
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "wide" / "summary.json"))["scenario_source"],
            fs::absolute(lanker).string() + "#lanelet=3419,3432,3440,3667,3666,3489&band=0.15");
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"--scenario " + lanker + chain + " --centre-band 2",
            "--centre-band = 2: expected a distance within (0, 1] m"},
           {"--scenario " + example + " --planning-problem 9", "--planning-problem = 9: names no planning problem"},
           {"--scenario " + lanker + " --lanelet 3419,3440", "--lanelet = 3440: is not a successor of lanelet 3419"},
           {"--scenario " + lanker, "the file has no planning problem; name the route with --lanelet"},
           {"--scenario " + example + " --road 1", "--road/--lane"},
           {"--scenario a12-exit --lanelet 1", "--lanelet/--planning-problem"}}) {
    const Result bad = run("plan " + args + " --weight 1 --out " + (dir / "bad").string());
    EXPECT_EQ(bad.code, 2) << args << ": " << bad.out;
    EXPECT_NE(bad.out.find(message), std::string::npos) << bad.out;
    EXPECT_FALSE(fs::exists(dir / "bad"));
  }
}

// A CommonRoad KS solution (a real one, DEU_Ibbenbueren-10_2_T-1) tracked without a
// scenario: its steps are --time-step long; without one it exits 2 and writes nothing.
// track --trajectory writes lane.csv, the plan, trajectory.json and the tracking files as one
// unit: one that cannot be written (a directory in its place) leaves the others as they were.
TEST(Cli, ATrajectoryRunIsWrittenAsOneUnit) {
  const fs::path dir = scratch("trajectory-unit");
  const std::string data = std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/";
  const std::string command = "-q track --trajectory " + data + "solution_KS2_SM1_DEU_Guetersloh-36_1_T-1_2020a.xml" +
                              " --scenario " + data + "DEU_Guetersloh-36_1_T-1.xml --out " + (dir / "run").string();
  fs::create_directories(dir / "run" / "trajectory.json" / "x");
  write(dir / "run" / "plan.csv", "an earlier plan");
  const Result blocked = run(command);
  EXPECT_EQ(blocked.code, 2) << blocked.out;
  EXPECT_EQ(slurp(dir / "run" / "plan.csv"), "an earlier plan");
  for (const char* name : {"lane.csv", "summary.json", "achieved.csv", "feasibility.json", "vehicle.json"})
    EXPECT_FALSE(fs::exists(dir / "run" / name)) << name;
  fs::remove_all(dir / "run" / "trajectory.json");
  const Result r = run(command);
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* name :
       {"lane.csv", "plan.csv", "summary.json", "trajectory.json", "achieved.csv", "feasibility.json"})
    EXPECT_TRUE(fs::exists(dir / "run" / name)) << name;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
  EXPECT_EQ(summary["scenario_source"], fs::absolute(dir / "run" / "lane.csv").string());
  EXPECT_NE(summary["world_source"].get<std::string>().find("DEU_Guetersloh-36_1_T-1.xml#problem=1"),
            std::string::npos);
}

TEST(Cli, ACommonRoadKsSolutionIsTrackedWithoutAScenario) {
  const fs::path dir = scratch("crsolution");
  const std::string solution =
      std::string(CALMRIDE_SOURCE_DIR) + "/examples/trajectories/solution_KS2_SM1_DEU_Ibbenbueren-10_2_T-1_2020a.xml";
  const Result none = run("track --trajectory " + solution + " --out " + (dir / "none").string());
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.out.find("--time-step: a CommonRoad solution counts time in steps"), std::string::npos) << none.out;
  EXPECT_FALSE(fs::exists(dir / "none"));
  const Result r = run("track --trajectory " + solution + " --time-step 0.1 --out " + (dir / "ks").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("34 points over 3.30 s, speeds given"), std::string::npos) << r.out;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "ks" / "summary.json"));
  EXPECT_EQ(summary["mode"], "external");
  EXPECT_NEAR(summary["travel_time_s"].get<double>(), 3.3, 0.1);  // the solution's 33 steps of 0.1 s
  EXPECT_TRUE(fs::exists(dir / "ks" / "feasibility.json"));
  EXPECT_TRUE(fs::exists(dir / "ks" / "lane.csv"));
  // A point-mass solution on the example scenario: its steps are the scenario's 0.1 s,
  // its speed |xVelocity, yVelocity|.
  std::string pm =
      "<CommonRoadSolution benchmark_id=\"PM1:JB1:ZAM_Calmride-1_1_T-1:2020a\"><pmTrajectory "
      "planningProblem=\"1\">";
  for (int k = 0; k <= 40; ++k)
    pm += "<pmState><x>" + std::to_string(10.0 + 1.2 * k) +
          "</x><y>-0.3</y><xVelocity>12</xVelocity><yVelocity>0"
          "</yVelocity><time>" +
          std::to_string(k) + "</time></pmState>";
  write(dir / "pm.xml", pm + "</pmTrajectory></CommonRoadSolution>");
  const Result on_road =
      run("track --trajectory " + (dir / "pm.xml").string() + " --scenario " + std::string(CALMRIDE_SOURCE_DIR) +
          "/examples/commonroad/ZAM_Calmride-1_1_T-1.xml --out " + (dir / "pm").string());
  ASSERT_EQ(on_road.code, 0) << on_road.out;
  EXPECT_NE(on_road.out.find("41 points over 4.00 s, speeds given"), std::string::npos) << on_road.out;
  const nlohmann::json pm_check = nlohmann::json::parse(slurp(dir / "pm" / "trajectory.json"));
  EXPECT_NEAR(pm_check["s_last_m"].get<double>() - pm_check["s_first_m"].get<double>(), 48.0, 0.05);
  // With a CommonRoad scenario it drives its own path (a lane through its points), judged in the world.
  EXPECT_NEAR(pm_check["max_offset_m"].get<double>(), 0.0, 1e-9);
  EXPECT_TRUE(fs::exists(dir / "pm" / "lane.csv"));
  const nlohmann::json pm_verdict = nlohmann::json::parse(slurp(dir / "pm" / "feasibility.json"));
  EXPECT_EQ(pm_verdict["road_users"]["count"], 2);
  EXPECT_EQ(pm_verdict["road"]["planned_outside_s"], 0.0);
  EXPECT_EQ(pm_verdict["start"]["matches"], true);  // at (10, -0.3) at 12 m/s, as the planning problem
  EXPECT_NE(on_road.out.find("road users    2: planned"), std::string::npos) << on_road.out;
  // A solution for another planning problem than the one asked is refused naming those it has.
  const Result other =
      run("track --trajectory " + solution + " --time-step 0.1 --scenario " + std::string(CALMRIDE_SOURCE_DIR) +
          "/examples/commonroad/ZAM_Calmride-1_1_T-1.xml --planning-problem 4 --out " + (dir / "o").string());
  EXPECT_EQ(other.code, 2);
  EXPECT_NE(other.out.find("names no planning problem"), std::string::npos) << other.out;
}
