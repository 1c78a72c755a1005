#pragma once
// `calmride sickness`: predicted motion sickness incidence of a run directory's
// motion (achieved, planned or a reconstructed human drive) or of a head-frame
// motion file, written as sickness.csv and sickness.json (docs/SICKNESS.md).
#include "calmride/planner/sickness.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace calmride::app {

struct SicknessSpec {
  planner::SicknessOptions options;
  int repeat = 1;            // laps back to back
  std::string use = "auto";  // the run's motion: achieved, planned or reconstructed (auto: the first of these present)
  std::string source = "sickness request";  // names the origin of these fields in messages
};
// "x,y,z" in metres, each within 5 m of the centre of mass.
Eigen::Vector3d parse_seat(const std::string& text, const std::string& source);

struct SicknessResult {
  planner::SicknessTrace trace;  // every 0.1 s
  planner::SicknessSummary summary;
  std::string motion;          // what was scored: achieved, planned, reconstructed or head (a motion file)
  std::filesystem::path file;  // the file the motion came from
};
// InputError on a missing motion, bad files or a total duration above 48 h.
SicknessResult sickness_of_run(const std::filesystem::path& run_dir, const SicknessSpec& spec);
// A CSV with columns t, fx, fy, fz (specific force, m/s^2) and wx, wy, wz (rad/s), head frame.
SicknessResult sickness_of_motion_file(const std::filesystem::path& csv, const SicknessSpec& spec);

nlohmann::json sickness_json(const SicknessResult& result, const SicknessSpec& spec);
// sickness.csv and sickness.json into `out`; with `summary` (a run's summary.json
// that exists) its "sickness" object as well, all or nothing.
void write_sickness(const std::filesystem::path& out, const SicknessResult& result, const SicknessSpec& spec,
                    const std::filesystem::path& summary = {});
std::string brief_report(const SicknessResult& result, const SicknessSpec& spec);

}  // namespace calmride::app
