// A seeded mutation fuzzer over calmride's input files: scenario JSON, plan.csv,
// achieved.csv, planner options, vehicle parameters, gains, drive logs and sweep
// configs, each mutated and fed to the commands that read it; and hostile output
// paths (spaces, quotes, $(), unicode, over-long names, a file where a directory
// belongs). A failing command leaves its directory as it was. Every case must end with exit code 0, 1 or 2 (never a
// signal, never a hang: each is killed after 30 s), and a bad input (2)
// must come with an error message naming its file. Deterministic: fixed seed
// and case counts.
#include "program.hpp"
#include "scratch.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Outcome = calmride::test::ProgramResult;

// calmride -q with these arguments, without a shell, killed after 30 s.
Outcome run_args(std::vector<std::string> argv) {
  argv.insert(argv.begin(), {CALMRIDE_BIN, "-q"});
  return calmride::test::run_program(argv, 30.0);
}
// The same with blank-separated arguments.
Outcome run(const std::string& args) { return run_args(calmride::test::split_words(args)); }

using calmride::test::slurp;

void write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

// Replaces one value somewhere in `doc` (or drops a key, or adds an unknown one).
void mutate(json& doc, std::mt19937& rng) {
  static const std::vector<json> nasty = {json(-1),
                                          json(0),
                                          json(1e308),
                                          json(-1e308),
                                          json(1e-300),
                                          json(2147483648.0),
                                          json(18446744073709551615ULL),
                                          json("x"),
                                          json(nullptr),
                                          json::array(),
                                          json::object(),
                                          json(true),
                                          json(std::string(5000, 'a')),
                                          json::array({1, 2, 3})};
  json* node = &doc;
  for (int depth = 0; depth < 4 && (node->is_object() || node->is_array()) && !node->empty(); ++depth) {
    if (std::uniform_int_distribution<int>(0, 2)(rng) == 0) break;
    const std::size_t i = std::uniform_int_distribution<std::size_t>(0, node->size() - 1)(rng);
    if (node->is_object()) {
      auto it = node->begin();
      std::advance(it, static_cast<std::ptrdiff_t>(i));
      if (!(it->is_object() || it->is_array()) || depth == 3) {
        switch (std::uniform_int_distribution<int>(0, 2)(rng)) {
          case 0:
            node->erase(it.key());
            return;
          case 1:
            (*node)["unknown_key"] = 1;
            return;
          default:
            *it = nasty[std::uniform_int_distribution<std::size_t>(0, nasty.size() - 1)(rng)];
            return;
        }
      }
      node = &*it;
    } else {
      node = &(*node)[i];
    }
  }
  *node = nasty[std::uniform_int_distribution<std::size_t>(0, nasty.size() - 1)(rng)];
}

// Replaces one cell of a CSV table (or drops or repeats a line).
std::string mutate_csv(const std::string& text, std::mt19937& rng) {
  std::vector<std::string> lines;
  for (std::istringstream in(text);;) {
    std::string line;
    if (!std::getline(in, line)) break;
    lines.push_back(line);
  }
  static const std::vector<std::string> cells = {"nan", "inf", "-1", "0", "1e308", "", "abc", "1e-320", "999999999999"};
  const std::size_t row = std::uniform_int_distribution<std::size_t>(0, lines.size() - 1)(rng);
  switch (std::uniform_int_distribution<int>(0, 4)(rng)) {
    case 0:
      lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(row));
      break;
    case 1:
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(row), lines[row]);
      break;
    default: {
      std::vector<std::string> fields;
      for (std::istringstream in(lines[row]);;) {
        std::string f;
        if (!std::getline(in, f, ',')) break;
        fields.push_back(f);
      }
      if (fields.empty()) break;
      fields[std::uniform_int_distribution<std::size_t>(0, fields.size() - 1)(rng)] =
          cells[std::uniform_int_distribution<std::size_t>(0, cells.size() - 1)(rng)];
      std::string joined;
      for (std::size_t i = 0; i < fields.size(); ++i) joined += (i ? "," : "") + fields[i];
      lines[row] = joined;
    }
  }
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

// One case: the exit code is 0, 1 or 2; on 2 the message names `file`.
void check(const Outcome& r, const fs::path& file, const std::string& what) {
  EXPECT_FALSE(r.timed_out) << what << ": still running after 30 s";
  EXPECT_TRUE(r.code == 0 || r.code == 1 || r.code == 2) << what << ": exit " << r.code << "\n" << r.out;
  if (r.code == 2) {
    EXPECT_NE(r.out.find(file.filename().string()), std::string::npos) << what << " names no file:\n" << r.out;
  }
}

// Every file under `dir` with its contents.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    files[e.path().string()] = e.is_regular_file() ? slurp(e.path()) : std::string("<dir>");
  return files;
}

}  // namespace

TEST(Fuzz, MutatedScenariosAreRoutedAndPlannedOrRejected) {
  std::mt19937 rng(20261213);
  const json base = json::parse(slurp(fs::path(CALMRIDE_SOURCE_DIR) / "scenarios/data/s-bend.json"));
  const fs::path dir = calmride::test::scratch_dir("fuzz_scenarios");
  for (int i = 0; i < 40; ++i) {
    json doc = base;
    mutate(doc, rng);
    const fs::path file = dir / ("scenario" + std::to_string(i) + ".json");
    write(file, doc.dump());
    check(run("route --scenario " + file.string()), file,
          "route #" + std::to_string(i) + " " + doc.dump().substr(0, 300));
    check(run("plan --scenario " + file.string() + " --objective ma --weight 2 --out " +
              (dir / ("p" + std::to_string(i))).string()),
          file, "plan #" + std::to_string(i) + " " + doc.dump().substr(0, 300));
  }
}

TEST(Fuzz, MutatedPlansOptionsVehiclesAndGainsAreTrackedOrRejected) {
  std::mt19937 rng(1213);
  const fs::path dir = calmride::test::scratch_dir("fuzz_runs");
  const fs::path plan = dir / "plan";
  ASSERT_EQ(run("plan --scenario s-bend --objective ma --weight 2 --out " + plan.string()).code, 0);
  const std::string csv = slurp(plan / "plan.csv"), summary = slurp(plan / "summary.json");
  for (int i = 0; i < 30; ++i) {
    const fs::path copy = dir / ("plan" + std::to_string(i));
    fs::create_directories(copy);
    write(copy / "plan.csv", mutate_csv(csv, rng));
    write(copy / "summary.json", summary);
    check(run("track --plan " + copy.string()), copy / "plan.csv", "track of mutated plan #" + std::to_string(i));
  }
  const std::vector<std::pair<std::string, json>> files = {
      {"options", json{{"comfort", {{"lateral_band_hz", {0.0315, 0.2}}, {"tail_duration", 30}}},
                       {"solver", {{"max_iterations", 3000}, {"tolerance", 1e-8}}},
                       {"end", {{"fix_offset", true}, {"offset", 0.0}}}}},
      {"vehicle",
       json{{"mass", 1650}, {"friction", 0.9}, {"track_width", 1.62}, {"cog_height", 0.6}, {"wheelbase", 2.68}}},
      {"gains", json{{"stanley", {{"gain", 2.5}}}, {"lqr", {{"q_lateral", 1.0}}}, {"control_dt", 0.01}}},
      {"thresholds", json{{"max_lateral_error", 0.5}, {"max_friction_use", 0.95}, {"max_path_lateral_ratio", 1.15}}}};
  for (const auto& [kind, base] : files)
    for (int i = 0; i < 15; ++i) {
      json doc = base;
      mutate(doc, rng);
      const fs::path file = dir / (kind + std::to_string(i) + ".json");
      write(file, doc.dump());
      const std::string what = kind + " #" + std::to_string(i) + " " + doc.dump().substr(0, 300);
      if (kind == "options")
        check(run("plan --scenario s-bend --objective ma --weight 2 --options " + file.string() + " --out " +
                  (dir / ("o" + std::to_string(i))).string()),
              file, what);
      else
        check(run("track --plan " + plan.string() + " --" + kind + " " + file.string() + " --out " +
                  (dir / (kind + "_run" + std::to_string(i))).string()),
              file, what);
    }
}

TEST(Fuzz, MutatedDriveLogsAndSweepConfigsAreEvaluatedOrRejected) {
  std::mt19937 rng(2027);
  const fs::path dir = calmride::test::scratch_dir("fuzz_drives");
  const fs::path run_dir = dir / "run", log = dir / "log.csv";
  ASSERT_EQ(run("plan --scenario s-bend --objective ma --weight 2 --out " + run_dir.string()).code, 0);
  ASSERT_EQ(run("track --plan " + run_dir.string()).code, 0);
  ASSERT_EQ(run("synth-log --run " + run_dir.string() + " --out " + log.string()).code, 0);
  const std::string text = slurp(log);
  for (int i = 0; i < 20; ++i) {
    const fs::path file = dir / ("log" + std::to_string(i) + ".csv");
    write(file, mutate_csv(text, rng));
    check(run("evaluate --log " + file.string() + " --scenario s-bend --out " +
              (dir / ("e" + std::to_string(i))).string()),
          file, "evaluate of mutated log #" + std::to_string(i));
  }
  const json sweep = {{"scenarios", {"s-bend"}}, {"objectives", {"ma"}}, {"weights", {2.0}}};
  for (int i = 0; i < 15; ++i) {
    json doc = sweep;
    mutate(doc, rng);
    const fs::path file = dir / ("sweep" + std::to_string(i) + ".json");
    write(file, doc.dump());
    check(run("sweep --config " + file.string() + " --out " + (dir / ("s" + std::to_string(i))).string()), file,
          "sweep #" + std::to_string(i) + " " + doc.dump().substr(0, 300));
  }
}

// achieved.csv mutated under plot, sickness and synth-log, which read it (a
// command that fails leaves the run directory exactly as it was), and
// head-frame motion files under sickness.
TEST(Fuzz, MutatedAchievedLogsAreReadOrRejectedWithoutChangingTheRun) {
  std::mt19937 rng(1312);
  const fs::path dir = calmride::test::scratch_dir("fuzz_achieved");
  const fs::path base = dir / "base";
  ASSERT_EQ(run("plan --scenario s-bend --objective ma --weight 2 --out " + base.string()).code, 0);
  ASSERT_EQ(run("track --plan " + base.string()).code, 0);
  const std::string achieved = slurp(base / "achieved.csv");
  // A head-frame motion for `sickness --motion`.
  std::string motion = "t,fx,fy,fz,wx,wy,wz\n";
  for (int k = 0; k <= 300; ++k) motion += std::to_string(0.1 * k) + ",0.5,-0.2,9.81,0,0.01,0.05\n";
  for (int i = 0; i < 15; ++i) {
    const fs::path file = dir / ("motion" + std::to_string(i) + ".csv");
    write(file, mutate_csv(motion, rng));
    check(run("sickness --motion " + file.string() + " --out " + (dir / ("m" + std::to_string(i))).string()), file,
          "mutated motion #" + std::to_string(i));
  }
  for (int i = 0; i < 20; ++i) {
    const fs::path copy = dir / ("run" + std::to_string(i));
    fs::create_directories(copy);
    for (const char* f : {"plan.csv", "summary.json", "vehicle.json"}) fs::copy_file(base / f, copy / f);
    write(copy / "achieved.csv", mutate_csv(achieved, rng));
    const std::string what = "mutated achieved.csv #" + std::to_string(i);
    for (const std::string& command : {"sickness --run " + copy.string(), "plot --run " + copy.string(),
                                       "synth-log --run " + copy.string() + " --out " + (copy / "log.csv").string()}) {
      const auto before = snapshot(copy);
      const Outcome r = run(command);
      check(r, copy / "achieved.csv", what + ": " + command);
      if (r.code != 0) {
        EXPECT_EQ(snapshot(copy), before) << what << ": " << command << " changed the run on failure";
      }
    }
  }
}

// Output paths a shell or a careless format string would trip on: they work
// (exit 0) and run nothing; names too long for the file system and a file where
// a directory belongs are bad input (exit 2) and leave nothing behind.
TEST(Fuzz, HostilePathsWorkOrAreRejectedCleanly) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_paths");
  const std::vector<std::string> names = {
      "with space",   "quote'\"double", "$(touch INJECTED)", "`touch INJECTED`", "semi;colon|pipe&",
      "ünïcødé-路径", "-dash",          "percent%s%n",       "new\nline"};
  for (const std::string& name : names) {
    const fs::path run_dir = dir / name;
    const std::string what = "path '" + name + "'";
    const Outcome plan =
        run_args({"plan", "--scenario", "s-bend", "--objective", "ma", "--weight", "2", "--out", run_dir.string()});
    ASSERT_EQ(plan.code, 0) << what << "\n" << plan.out;
    EXPECT_EQ(run_args({"track", "--plan", run_dir.string()}).code, 0) << what;
    EXPECT_EQ(run_args({"plot", "--run", run_dir.string()}).code, 0) << what;
    EXPECT_EQ(run_args({"sickness", "--run", run_dir.string()}).code, 0) << what;
    const Outcome video = run_args({"render", "--run", run_dir.string(), "--out", (run_dir / (name + ".mp4")).string(),
                                    "--width", "64", "--height", "64", "--fps", "2", "--end", "0.5"});
    EXPECT_EQ(video.code, 0) << what << "\n" << video.out;
    EXPECT_TRUE(fs::exists(run_dir / (name + ".mp4"))) << what;
    for (const char* f : {"plan.csv", "achieved.csv", "feasibility.json", "figure_motion.png", "sickness.json"})
      EXPECT_TRUE(fs::exists(run_dir / f)) << what << ": " << f;
  }
  for (const auto& e : fs::recursive_directory_iterator(dir)) EXPECT_NE(e.path().filename(), "INJECTED") << e.path();
  EXPECT_FALSE(fs::exists("INJECTED"));

  // A component longer than the file system allows, and a regular file where a directory belongs.
  write(dir / "plainfile", "x");
  for (const fs::path& out : {dir / std::string(300, 'n'), dir / "plainfile" / "run"}) {
    const auto before = snapshot(dir);
    const Outcome r =
        run_args({"plan", "--scenario", "s-bend", "--objective", "ma", "--weight", "2", "--out", out.string()});
    EXPECT_EQ(r.code, 2) << out << "\n" << r.out;
    EXPECT_EQ(snapshot(dir), before) << out;
  }
  const fs::path good = dir / "with space";
  const auto before = snapshot(good);
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"render", "--run", good.string(), "--out",
                                 (good / (std::string(250, 'v') + ".mp4")).string()},
        std::vector<std::string>{"render", "--run", good.string(), "--out", (dir / "plainfile" / "v.mp4").string()},
        std::vector<std::string>{"plot", "--run", good.string(), "--out", (dir / "plainfile" / "figs").string()},
        std::vector<std::string>{"sickness", "--run", good.string(), "--out", (dir / "plainfile" / "s").string()}}) {
    const Outcome r = run_args(args);
    EXPECT_EQ(r.code, 2) << args[0] << " " << args.back() << "\n" << r.out;
  }
  EXPECT_EQ(snapshot(good), before);
}

// The addendum's four cases (hardening, round 3).
// 1. One road whose section has 4 000 lanes: the import was cubic in the lanes
//    (over 300 s); it is near linear now. The 30 s limit is the harness's hang
//    guard, not a timing goal (bench_opendrive measures: 0.05 s).
TEST(Fuzz, ASectionOfThousandsOfLanesImports) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_wide");
  std::string right;
  for (int i = 1; i <= 4000; ++i)
    right += "<lane id=\"-" + std::to_string(i) +
             "\" type=\"driving\"><width sOffset=\"0\" a=\"3.5\" b=\"0\" c=\"0\" d=\"0\"/></lane>";
  write(dir / "wide.xodr",
        "<?xml version=\"1.0\"?><OpenDRIVE><header revMajor=\"1\" revMinor=\"6\"/><road id=\"1\" length=\"100\" "
        "junction=\"-1\">"
        "<planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" "
        "length=\"100\"><line/></geometry></planView><lanes><laneSection s=\"0\">"
        "<center><lane id=\"0\" type=\"none\"/></center><right>" +
            right + "</right></laneSection></lanes></road></OpenDRIVE>");
  const Outcome r = run_args(
      {"route", "--scenario", (dir / "wide.xodr").string(), "--lane", "-1000", "--out", (dir / "route").string()});
  EXPECT_FALSE(r.timed_out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir / "route" / "route.csv"));
}

// 2. drive writes its run directory as one unit: with any one of its files
//    blocked (a directory of that name) it exits 2 and writes none of the others.
TEST(Fuzz, DriveWritesItsRunDirectoryAsOneUnit) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_drive_unit");
  for (const char* blocked : {"replans.csv", "vehicle.json", "plan.csv", "summary.json"}) {
    const fs::path out = dir / blocked;
    fs::create_directories(out / blocked);
    const auto before = snapshot(out);
    const Outcome r = run_args({"drive", "--scenario", "s-bend", "--planner", "rh", "--weight", "2", "--tp", "3",
                                "--ts", "0.5", "--out", out.string()});
    EXPECT_EQ(r.code, 2) << blocked << "\n" << r.out;
    EXPECT_NE(r.out.find(blocked), std::string::npos) << r.out;
    EXPECT_EQ(snapshot(out), before) << blocked;
  }
}

// 3. render --out with a file name longer than the file system allows: exit 2
//    like every other command (it was "internal error: filesystem error").
TEST(Fuzz, RenderToAFileNameTooLongIsBadInput) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_render_name");
  ASSERT_EQ(
      run_args({"plan", "--scenario", "s-bend", "--objective", "ma", "--weight", "2", "--out", (dir / "run").string()})
          .code,
      0);
  ASSERT_EQ(run_args({"track", "--plan", (dir / "run").string()}).code, 0);
  for (std::size_t n : {252, 300, 1000}) {
    const Outcome r =
        run_args({"render", "--run", (dir / "run").string(), "--out", (dir / (std::string(n, 'r') + ".mp4")).string()});
    EXPECT_EQ(r.code, 2) << n << "\n" << r.out;
    EXPECT_NE(r.out.find("the file name is too long"), std::string::npos) << r.out;
  }
  const Outcome deep =
      run_args({"render", "--run", (dir / "run").string(), "--out", (dir / std::string(300, 'd') / "v.mp4").string()});
  EXPECT_EQ(deep.code, 2) << deep.out;
}

// 4. sickness --motion: a UTF-8 byte-order mark and CRLF line ends are read; a
//    motion whose one lap (span plus a sample interval) exceeds 48 h is refused
//    naming the file, not --repeat.
TEST(Fuzz, MotionFilesWithAByteOrderMarkOrSpanningDaysAreHandled) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_motion");
  write(
      dir / "bom.csv",
      "\xEF\xBB\xBFt,fx,fy,fz,wx,wy,wz\r\n0,0,0,9.81,0,0,0\r\n0.1,0.1,0,9.81,0,0,0.01\r\n0.2,0.2,0,9.81,0,0,0.01\r\n");
  const Outcome bom = run_args({"sickness", "--motion", (dir / "bom.csv").string(), "--out", (dir / "bom").string()});
  EXPECT_EQ(bom.code, 0) << bom.out;
  EXPECT_TRUE(fs::exists(dir / "bom" / "sickness.json"));
  write(dir / "days.csv", "t,fx,fy,fz,wx,wy,wz\n0,0,0,9.81,0,0,0\n172800,0.1,0,9.81,0,0,0.01\n");
  const Outcome days =
      run_args({"sickness", "--motion", (dir / "days.csv").string(), "--out", (dir / "days").string()});
  EXPECT_EQ(days.code, 2) << days.out;
  EXPECT_NE(days.out.find("days.csv: t = 172800"), std::string::npos) << days.out;
  EXPECT_EQ(days.out.find("--repeat"), std::string::npos) << days.out;
  EXPECT_FALSE(fs::exists(dir / "days" / "sickness.json"));
}

// Hardening round 4, item 7: an XML number is decimal in every XML reader (strtod read
// "0x64" as 100): a CommonRoad scenario, an OpenDRIVE road and a CommonRoad solution with
// hexadecimal, inf or nan text exit 2 naming the element and the text, and write nothing.
TEST(Fuzz, XmlNumbersAreDecimalInEveryReader) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_xml_decimal");
  const std::string data = std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/";
  const auto read = [](const std::string& path) { return calmride::test::slurp(path); };
  const auto replaced = [](std::string text, const std::string& from, const std::string& to) {
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  const std::string scenario = read(data + "DEU_A9-3_1_T-1.xml"),
                    solution = read(data + "solution_KS2_SM1_DEU_Guetersloh-36_1_T-1_2020a.xml"),
                    road = read(std::string(CALMRIDE_SOURCE_DIR) + "/scenarios/data/exit-ramp.xodr");
  for (const char* text : {"0x64", "inf", "nan", "0X1p3"}) {
    write(dir / "a9.xml", replaced(scenario, "<x>331.22634</x>", std::string("<x>") + text + "</x>"));
    const Outcome s = run("route --scenario " + (dir / "a9.xml").string() + " --out " + (dir / "s").string());
    EXPECT_EQ(s.code, 2) << s.out;
    EXPECT_NE(s.out.find("planningProblem[id=1]/initialState/position/point/x = \"" + std::string(text)),
              std::string::npos)
        << s.out;
    write(dir / "road.xodr", replaced(road, "length=\"200\"", std::string("length=\"") + text + "\""));
    const Outcome r = run("route --scenario " + (dir / "road.xodr").string() + " --out " + (dir / "r").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("\"" + std::string(text) + "\": is not a finite decimal number"), std::string::npos) << r.out;
    write(dir / "solution.xml", replaced(solution, "<x>200.05766</x>", std::string("<x>") + text + "</x>"));
    const Outcome t =
        run("track --trajectory " + (dir / "solution.xml").string() + " --time-step 0.1 --out " + (dir / "t").string());
    EXPECT_EQ(t.code, 2) << t.out;
    EXPECT_NE(t.out.find("ksTrajectory[planningProblem=1]/ksState[0]/x = \"" + std::string(text)), std::string::npos)
        << t.out;
    for (const char* out : {"s", "r", "t"}) EXPECT_FALSE(fs::exists(dir / out)) << out;
  }
}

// Hardening round 4, item 6: the root element is found as XML finds it, past a declaration,
// comments holding '<' and '>', processing instructions and a DOCTYPE with an internal subset.
TEST(Fuzz, TheRootElementIsFoundPastTheProlog) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_xml_root");
  const std::string data = std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/";
  const auto read = [](const std::string& path) { return calmride::test::slurp(path); };
  const std::string prolog =
      "<?xml version=\"1.0\"?>\n<!-- a > b <x -->\n<?style type=\"text/xsl\" href=\"a>b\"?>\n"
      "<!DOCTYPE root [ <!ENTITY e \"<x>\"> ]>\n<!--<y>-->";
  std::string scenario = read(data + "DEU_A9-3_1_T-1.xml");
  scenario = prolog + scenario.substr(scenario.find("<commonRoad"));
  write(dir / "a9.xml", scenario);
  const Outcome s = run("route --scenario " + (dir / "a9.xml").string() + " --out " + (dir / "s").string());
  EXPECT_EQ(s.code, 0) << s.out;
  std::string solution = read(data + "solution_KS2_SM1_DEU_Guetersloh-36_1_T-1_2020a.xml");
  solution = prolog + solution.substr(solution.find("<CommonRoadSolution"));
  write(dir / "solution.xml", solution);
  const Outcome t =
      run("track --trajectory " + (dir / "solution.xml").string() + " --time-step 0.1 --out " + (dir / "t").string());
  EXPECT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("34 points over 3.30 s"), std::string::npos) << t.out;
  write(dir / "open.xml", "<!-- a comment that never ends <commonRoad>");
  const Outcome open = run("route --scenario " + (dir / "open.xml").string() + " --out " + (dir / "o").string());
  EXPECT_EQ(open.code, 2) << open.out;
}

// Hardening round 4, items 2 and 12: trajectories and solutions that were taken silently.
TEST(Fuzz, TrajectoryQuirksAreRefusedNamingWhere) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_trajectory_quirks");
  const auto expect_refused = [&](const std::string& name, const std::string& text, const std::string& needle) {
    write(dir / name, text);
    const Outcome r = run_args({"track", "--trajectory", (dir / name).string(), "--time-step", "0.1", "--out",
                                (dir / ("out-" + name)).string()});
    EXPECT_EQ(r.code, 2) << name << "\n" << r.out;
    EXPECT_NE(r.out.find(needle), std::string::npos) << name << "\n" << r.out;
    EXPECT_FALSE(fs::exists(dir / ("out-" + name))) << name;
  };
  // Derived speeds meet a v column's range: times in tiny steps give speeds no car drives.
  for (const double step : {1e-300, 1e-4}) {  // 1e-4 s per metre: 10 km/s
    std::string rows = "t,x,y\n";
    for (int k = 0; k < 20; ++k) {
      char t[40];
      std::snprintf(t, sizeof t, "%.17g", k * step);
      rows += std::string(t) + "," + std::to_string(k) + ",0\n";
    }
    expect_refused("steps-" + std::to_string(step) + ".csv", rows, "(are the times in seconds?)");
  }
  expect_refused("two-x.csv", "t,x,y,x\n0,0,0,0\n1,1,0,1\n", "column x: appears twice in the header");
  expect_refused("nul.csv",
                 std::string("t,x,y\n0,0,0\n1,1\0"
                             "5,0\n",
                             17),
                 "row 3, column x");
  const auto ks = [](const std::string& states) {
    return "<CommonRoadSolution benchmark_id=\"KS2:SM1:ZAM_Test-1_1_T-1:2020a\"><ksTrajectory planningProblem=\"1\">" +
           states + "</ksTrajectory></CommonRoadSolution>";
  };
  const auto state = [](const std::string& x, const std::string& v, const std::string& t) {
    return "<ksState><x>" + x + "</x><y>0</y><steeringAngle>0</steeringAngle><velocity>" + v +
           "</velocity><orientation>0</orientation><time>" + t + "</time></ksState>";
  };
  expect_refused("fractional.xml", ks(state("0", "10", "0") + state("1", "10", "0.5")),
                 "ksState[1]/time = 0.5: must be a whole time step");
  expect_refused("reversing.xml", ks(state("0", "-2", "0") + state("-0.2", "-2", "1")),
                 "ksState[0]/velocity = -2: is negative");
  std::string twice = ks(state("0", "10", "0") + state("1", "10", "1"));
  twice.insert(twice.find("</CommonRoadSolution>"), "<ksTrajectory planningProblem=\"1\">" + state("5", "10", "0") +
                                                        state("6", "10", "1") + "</ksTrajectory>");
  expect_refused("twice.xml", twice,
                 "ksTrajectory[planningProblem=1]: a second trajectory for the same planning problem");
}

// Hardening round 4, item 3: a trajectory projected on a route's lane with points before its
// start or beyond its end is refused naming the row, not folded onto the ends.
TEST(Fuzz, TrajectoryPointsBeyondTheRouteAreRefused) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_trajectory_beyond");
  write(dir / "line.csv", "x,y\n0,0\n50,0\n100,0\n");  // a straight 100 m lane
  for (const auto& [x0, needle] : {std::pair{-50.0, "row 2, column x = -50: (y 0) lies 50 m before the start of line"},
                                   std::pair{2.0, "m beyond the end of line's route (100 m)"}}) {
    std::string csv = "t,x,y,v\n";
    for (int k = 0; k <= 74; ++k) csv += std::to_string(0.1 * k) + "," + std::to_string(x0 + 2.0 * k) + ",0,20\n";
    write(dir / "beyond.csv", csv);
    const Outcome r = run_args({"track", "--trajectory", (dir / "beyond.csv").string(), "--scenario",
                                (dir / "line.csv").string(), "--out", (dir / "out").string()});
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(needle), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
}

// Hardening round 4, item 4: invalid UTF-8 in a path, a benchmark id or a lanelet id ended as
// "internal error: json type_error.316" (exit 1): the JSON written holds U+FFFD instead.
TEST(Fuzz, InvalidUtf8IsWrittenAsReplacementCharacters) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_utf8");
  std::ifstream in(std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/DEU_A9-3_1_T-1.xml");
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  xml.replace(xml.find("benchmarkID=\"DEU_A9-3_1_T-1\""), 28, "benchmarkID=\"DEU_A9\xff\"");
  const std::string scenario = (dir / "a9\xfe.xml").string(), out = (dir / "out\xfd").string();
  write(scenario, xml);
  const Outcome plan = run_args({"plan", "--scenario", scenario, "--objective", "ma", "--weight", "1", "--out", out});
  ASSERT_EQ(plan.code, 0) << plan.out;
  std::ifstream summary(fs::path(out) / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(summary);  // strict: valid UTF-8
  EXPECT_NE(j["scenario"].get<std::string>().find("\xEF\xBF\xBD"), std::string::npos) << j["scenario"];
  const Outcome route = run_args({"route", "--scenario", scenario, "--out", out + "/route"});
  ASSERT_EQ(route.code, 0) << route.out;
  std::ifstream route_json(fs::path(out) / "route" / "route.json");
  EXPECT_NO_THROW(nlohmann::json::parse(route_json));
}

// Hardening round 4, item 5: a scenario reference records its values so that none can forge
// another selection, and reads any path back (one holding '#'); the round trip: test_scenarios.
TEST(Fuzz, ScenarioReferencesCannotBeForgedAndReadAnyPath) {
  // Through the CLI: a forged problem id is a problem id that does not exist; a path with '#' plans and tracks.
  const fs::path dir = calmride::test::scratch_dir("fuzz_refs") / "a#b";
  fs::create_directories(dir);
  const std::string example = std::string(CALMRIDE_SOURCE_DIR) + "/examples/commonroad/ZAM_Calmride-1_1_T-1.xml";
  fs::copy_file(example, dir / "x#y.xml");
  const Outcome bad = run_args({"plan", "--scenario", (dir / "x#y.xml").string(), "--planning-problem", "1&problem=2",
                                "--objective", "ma", "--weight", "1", "--out", (dir / "bad").string()});
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("1&problem=2"), std::string::npos) << bad.out;
  const Outcome plan = run_args({"plan", "--scenario", (dir / "x#y.xml").string(), "--planning-problem", "1",
                                 "--objective", "ma", "--weight", "1", "--out", (dir / "run").string()});
  ASSERT_EQ(plan.code, 0) << plan.out;
  const Outcome track = run_args({"track", "--plan", (dir / "run").string()});
  EXPECT_EQ(track.code, 0) << track.out;
}

// Hardening round 4, item 8: implausible controller timing is refused naming the field.
TEST(Fuzz, ImplausibleControllerTimingIsRefused) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_gains_timing");
  ASSERT_EQ(
      run_args({"plan", "--scenario", "s-bend", "--objective", "ma", "--weight", "2", "--out", (dir / "run").string()})
          .code,
      0);
  for (const auto& [gains, field] :
       {std::pair{"{\"mpc\": {\"dt\": 1e-300}}", "mpc.dt"}, std::pair{"{\"control_dt\": 1e6}", "control_dt"},
        std::pair{"{\"control_dt\": 0.0001}", "control_dt"}}) {
    write(dir / "gains.json", gains);
    const Outcome r = run_args({"track", "--plan", (dir / "run").string(), "--controller", "mpc", "--gains",
                                (dir / "gains.json").string(), "--out", (dir / "out").string()});
    EXPECT_EQ(r.code, 2) << gains << "\n" << r.out;
    EXPECT_NE(r.out.find(field), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
}

// Hardening round 4, item 12: a tune --space whose bounds make gains no controller takes is refused
// naming the space file and its parameter, not "gains".
TEST(Fuzz, TuneSpaceBoundsAreCheckedAsGainsOfTheSpaceFile) {
  const fs::path dir = calmride::test::scratch_dir("fuzz_tune_space");
  ASSERT_EQ(
      run_args({"plan", "--scenario", "s-bend", "--objective", "ma", "--weight", "2", "--out", (dir / "run").string()})
          .code,
      0);
  write(dir / "space.json", R"({"params": [{"name": "mpc.dt", "min": 0.0001, "max": 0.1, "steps": 3}]})");
  const Outcome r = run_args({"tune", "--plan", (dir / "run").string(), "--controller", "mpc", "--space",
                              (dir / "space.json").string(), "--out", (dir / "tuned").string()});
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find((dir / "space.json").string() + " params[0]: mpc.dt = 0.0001"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "tuned"));
}
