// The external-planner protocol's cost per re-plan (docs/PROTOCOL.md):
//  1. calmride's own work: the request encoded (a12-exit, 8 s preview) and a
//     station-form answer of the same length decoded into a plan, in process;
//  2. the round trip through a planner process that answers at once with a
//     fixed line (Python reading a line, writing one): transport and both
//     sides' line handling, with no planning at all;
//  3. the same with examples/planners/lane_centre.py (which also plans).
// Usage: bench_protocol [ITERATIONS=2000]; prints medians and p99s in ms.
#include "planner_process.hpp"
#include "planner_protocol.hpp"

#include "calmride/core/interpolate.hpp"
#include "calmride/core/text.hpp"
#include "calmride/scenarios/scenario.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace calmride;
using Clock = std::chrono::steady_clock;

namespace {

struct Quantiles {
  double median, p99;
};
Quantiles quantiles(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {core::nearest_rank(v, 0.5), core::nearest_rank(v, 0.99)};
}
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// A station-form answer for the request: the lane centre at each station's v_max.
std::string answer_for(const nlohmann::json& request) {
  nlohmann::json stations = nlohmann::json::array();
  stations.push_back({{"s", request["state"]["s"]}, {"offset", 0.0}, {"v", request["state"]["v"]}});
  for (const auto& st : request["stations"])
    if (st["s"].get<double>() > request["state"]["s"].get<double>() + 0.1)
      stations.push_back({{"s", st["s"]}, {"offset", 0.0}, {"v", st["v_max"]}});
  return nlohmann::json{{"type", "plan"}, {"seq", request["seq"]}, {"stations", stations}}.dump();
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 2000;
  const scenarios::Route route(scenarios::load_scenario("a12-exit"));
  const scenarios::Polyline lane = scenarios::centre_line(route);
  app::protocol::CarState car;
  const scenarios::Station& at = route.stations()[route.stations().size() / 2];
  car.t = 30.0, car.x = at.centre.x, car.y = at.centre.y, car.heading = at.centre.heading, car.s = at.s,
  car.v = at.v_max;
  const nlohmann::json request = app::protocol::plan_request(1, car, route, 8.0, 0.2);
  const std::string answer = answer_for(request);

  std::vector<double> own;
  std::size_t request_bytes = 0;
  for (int i = 0; i < n; ++i) {
    const Clock::time_point t0 = Clock::now();
    const std::string line = app::protocol::plan_request_line(1, car, route, 8.0, 0.2);
    const app::protocol::Answer a = app::protocol::parse_answer(answer, 1, car, route, lane);
    own.push_back(ms_since(t0));
    request_bytes = line.size();
    if (!a.plan) return std::fprintf(stderr, "bench_protocol: %s\n", a.error.c_str()), 1;
  }
  const Quantiles q_own = quantiles(own);
  std::printf("request %zu bytes, %zu stations; answer %zu bytes\n", request_bytes, request["stations"].size(),
              answer.size());
  std::printf("calmride's side (encode request + decode answer into a plan): median %.3f ms, p99 %.3f ms\n",
              q_own.median, q_own.p99);

  const auto round_trips = [&](const std::string& command, const char* what) {
    app::PlannerProcess p(command);
    const Clock::time_point deadline = Clock::now() + std::chrono::seconds(10);
    std::string line;
    p.write_line(app::protocol::start_message("a12-exit", vehicle::VehicleParams{}, 0.2, 8.0).dump(), deadline);
    if (p.read_line(line, deadline) != app::PlannerProcess::Read::line)
      return std::fprintf(stderr, "%s did not start\n", what), 1;
    std::vector<double> trip;
    for (int i = 0; i < n; ++i) {
      const Clock::time_point t0 = Clock::now();
      p.discard_pending();
      p.write_line(app::protocol::plan_request_line(i + 1, car, route, 8.0, 0.2), t0 + std::chrono::seconds(5));
      if (p.read_line(line, t0 + std::chrono::seconds(5)) != app::PlannerProcess::Read::line)
        return std::fprintf(stderr, "%s: no answer\n", what), 1;
      const app::protocol::Answer a = app::protocol::parse_answer(line, i + 1, car, route, lane);
      trip.push_back(ms_since(t0));
      if (!a.plan && !a.stale()) return std::fprintf(stderr, "%s: %s\n", what, a.error.c_str()), 1;
    }
    p.write_line(app::protocol::end_message().dump(), Clock::now() + std::chrono::seconds(1));
    p.close();
    const Quantiles q = quantiles(trip);
    std::printf("%s: median %.3f ms, p99 %.3f ms per re-plan\n", what, q.median, q.p99);
    return 0;
  };
  // The fixed answer without seq, so every request takes it.
  nlohmann::json fixed = nlohmann::json::parse(answer);
  fixed.erase("seq");
  const std::string script =
      "import sys\nline = sys.argv[1] + '\\n'\nsys.stdout.write(sys.stdin.readline() and '{\"type\": \"ready\"}\\n'); "
      "sys.stdout.flush()\n"
      "for _ in sys.stdin:\n    sys.stdout.write(line); sys.stdout.flush()\n";
  const std::string quoted = [&] {  // single-quoted for /bin/sh
    std::string q = "'";
    for (char c : fixed.dump()) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  }();
  std::string pyq = "'";
  for (char c : script) pyq += c == '\'' ? std::string("'\\''") : std::string(1, c);
  pyq += "'";
  if (round_trips("python3 -c " + pyq + " " + quoted, "round trip, a planner answering a fixed line at once")) return 1;
  if (round_trips("python3 " + std::string(CALMRIDE_SOURCE_DIR) + "/examples/planners/lane_centre.py",
                  "round trip, examples/planners/lane_centre.py"))
    return 1;
  return 0;
}
