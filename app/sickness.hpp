#pragma once
// `calmride sickness`: predicted motion sickness incidence of a run directory's
// motion (achieved, planned or a reconstructed human drive) or of a head-frame
// motion file, written as sickness.csv and sickness.json (docs/SICKNESS.md).
#include "calmride/core/enum_names.hpp"
#include "calmride/planner/sickness.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

namespace calmride::app {

// The motion scored: a run directory's achieved, planned or reconstructed (human
// drive) motion, or a head-frame motion file.
enum class ScoredMotion { achieved, planned, reconstructed, head };
inline constexpr std::array<core::EnumName<ScoredMotion>, 4> scored_motion_names{
    {{"achieved", ScoredMotion::achieved},
     {"planned", ScoredMotion::planned},
     {"reconstructed", ScoredMotion::reconstructed},
     {"head", ScoredMotion::head}}};

struct SicknessSpec {
  planner::SicknessOptions options;
  int repeat = 1;  // laps back to back
  // A run's motion to score (achieved, planned or reconstructed); none: the first
  // present of achieved, reconstructed and planned.
  std::optional<ScoredMotion> use;
  std::string source = "sickness request";  // names the origin of these fields in messages
};
// "x,y,z" in metres, each within 5 m of the centre of mass.
Eigen::Vector3d parse_seat(const std::string& text, const std::string& source);

struct SicknessResult {
  planner::SicknessTrace trace;  // every 0.1 s
  planner::SicknessSummary summary;
  ScoredMotion motion = ScoredMotion::head;  // what was scored
  std::filesystem::path file;                // the file the motion came from
};
// The rules every scored head motion meets, from a file or from Python (InputError
// from `source`; `sample(k)` names sample k, e.g. "row 7"): at least two samples,
// finite, time increasing, |f| <= 1000 m/s^2, |w| <= 100 rad/s, and with `laps`
// (1 to 100 000, named by `laps_source`) at most 48 h of motion.
void check_head_motion(const planner::HeadMotion& motion, int laps, const std::string& source,
                       const std::function<std::string(std::size_t)>& sample, const std::string& laps_source);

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
