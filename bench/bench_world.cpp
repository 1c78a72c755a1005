// The road-user check's cost on a `track --trajectory` run: Guetersloh's KS solution in
// its scenario with USERS road users (its 5 and the rest planted on its lanelets, each
// driving along one at 8 m/s for the solution's 34 steps), the whole run
// (app::track_trajectory: read, lane, plan, track, verdict, world checks) against the
// same scenario with its road users removed; and the world checks alone. Best of 7.
// Usage: bench_world [USERS=100]
#include "best_of.hpp"
#include "calmride/core/csv.hpp"
#include "calmride/scenarios/commonroad.hpp"
#include "run_service.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <string>

using namespace calmride;
using calmride::bench::best_of;
namespace fs = std::filesystem;

namespace {

const std::string kData = std::string(CALMRIDE_SOURCE_DIR) + "/tests/data/commonroad/";

std::string read(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string state(const Eigen::Vector2d& p, double heading, int step, const char* tag) {
  return std::string("<") + tag + "><position><point><x>" + core::format_number(p.x()) + "</x><y>" +
         core::format_number(p.y()) + "</y></point></position><orientation><exact>" + core::format_number(heading) +
         "</exact></orientation><time><exact>" + std::to_string(step) + "</exact></time></" + tag + ">";
}

// A car driving lanelet `l`'s centre line at 8 m/s from its start.
std::string planted(const scenarios::commonroad::Lanelet& l, int id) {
  const std::vector<Eigen::Vector2d> c = l.centre();
  std::string xml = "<dynamicObstacle id=\"" + std::to_string(id) +
                    "\"><type>car</type><shape><rectangle><length>4.5</length><width>1.8</width></rectangle></shape>";
  std::size_t i = 0;
  double along = 0.0;  // m past point i
  for (int k = 0; k <= 33; ++k) {
    while (i + 2 < c.size() && along > (c[i + 1] - c[i]).norm()) along -= (c[i + 1] - c[i]).norm(), ++i;
    const Eigen::Vector2d d = c[i + 1] - c[i];
    const double u = std::min(1.0, along / std::max(d.norm(), 1e-9));
    xml += state(c[i] + u * d, std::atan2(d.y(), d.x()), k, k == 0 ? "initialState" : "state");
    if (k == 0) xml += "<trajectory>";
    along += 0.8;
  }
  return xml + "</trajectory></dynamicObstacle>";
}

}  // namespace

int main(int argc, char** argv) {
  const int users = argc > 1 ? std::atoi(argv[1]) : 100;
  const std::string original = read(kData + "DEU_Guetersloh-36_1_T-1.xml");
  const std::string solution = kData + "solution_KS2_SM1_DEU_Guetersloh-36_1_T-1_2020a.xml";
  const scenarios::commonroad::Document doc = scenarios::commonroad::parse_document(original, "guetersloh");
  std::string extra;
  for (int k = static_cast<int>(doc.obstacles.size()); k < users; ++k)
    extra += planted(doc.lanelets[static_cast<std::size_t>(k) % doc.lanelets.size()], 900000 + k);
  const std::size_t at = original.find("<planningProblem");
  const std::string crowded = original.substr(0, at) + extra + original.substr(at);
  const std::string empty = std::regex_replace(
      original, std::regex("<dynamicObstacle[\\s\\S]*?</dynamicObstacle>|<staticObstacle[\\s\\S]*?</staticObstacle>"),
      "");
  const fs::path dir = fs::temp_directory_path() / "calmride-bench-world";
  fs::create_directories(dir);
  std::ofstream(dir / "crowded.xml") << crowded;
  std::ofstream(dir / "empty.xml") << empty;

  app::TrajectoryRun run;
  const auto whole = [&](const char* name) {
    return best_of(7, [&] {
      run = app::track_trajectory(solution, scenarios::ScenarioRef{(dir / name).string(), {}}, dir / "lane.csv", {});
    });
  };
  const double with_users = whole("crowded.xml");
  const int counted = run.tracked.report.world->road_users;
  const tracking::WorldVerdict verdict = *run.tracked.report.world;
  const double without = whole("empty.xml");
  const scenarios::World world = *scenarios::load_world({(dir / "crowded.xml").string(), {}});
  const scenarios::MotionTrack planned = drives::motion_track(run.trajectory);
  scenarios::MotionTrack achieved;  // the car's log rows, as judge_world takes them
  for (const tracking::LogRow& row : run.tracked.log.rows)
    achieved.t.push_back(row.t + planned.t.front()), achieved.x.push_back(row.x), achieved.y.push_back(row.y),
        achieved.heading.push_back(row.heading), achieved.v.push_back(row.v);
  scenarios::World bare = world;
  bare.users.clear();
  const auto both = [&](const scenarios::World& w) {
    return best_of(7, [&] {
      scenarios::check_motion(w, planned, {4.508, 1.610, 0.0});
      scenarios::check_motion(w, achieved, tracking::body_footprint(run.car));
    });
  };
  const double checks = both(world), road_only = both(bare), users_share = checks - road_only;
  std::printf("road users             %d (the scenario's %zu and %d planted)\n", counted, doc.obstacles.size(),
              counted - static_cast<int>(doc.obstacles.size()));
  std::printf("track --trajectory     %.1f ms with them, %.1f ms without (file without obstacles): %+.1f %%\n",
              1e3 * with_users, 1e3 * without, 100.0 * (with_users / without - 1.0));
  std::printf("world checks           %.2f ms (the road alone %.2f ms): planned %zu states every 10 ms, car %zu rows\n",
              1e3 * checks, 1e3 * road_only, planned.size(), achieved.size());
  std::printf("road-user checks       %.2f ms: %.1f %% of the rest of the run with them\n", 1e3 * users_share,
              100.0 * users_share / (with_users - users_share));
  std::printf("planned min distance   %.2f m, collision %s\n", verdict.planned.users.min_distance.value_or(-1.0),
              verdict.planned.users.collision ? verdict.planned.users.collision->user.c_str() : "none");
  if (!std::getenv("KEEP")) fs::remove_all(dir);
  return 0;
}
