#include "sickness.hpp"

#include "calmride/core/csv.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"
#include "calmride/output/files.hpp"
#include "calmride/output/run_directory.hpp"
#include "calmride/tracking/closed_loop.hpp"

#include <cmath>
#include <map>
#include <sstream>

namespace calmride::app {
namespace fs = std::filesystem;
namespace {

constexpr double kMaxDuration = 48.0 * 3600.0;  // s: about 5 s of computing
constexpr double kRecordPeriod = 0.1;           // s: sickness develops over minutes

// One lap of a motion (s): its span and one more sample interval (laps join without a gap).
double lap_duration(const std::vector<double>& t) { return t.back() - t.front() + (t[1] - t[0]); }

// A motion that met check_head_motion, scored.
SicknessResult score(const planner::HeadMotion& motion, const SicknessSpec& spec, ScoredMotion what, fs::path file) {
  planner::SicknessIntegration integration;
  integration.laps = spec.repeat;
  integration.record_period = kRecordPeriod;
  SicknessResult r;
  r.trace = planner::predict_sickness(motion, planner::SicknessParams::of(spec.options.model), integration);
  r.summary = planner::summarise(r.trace);
  r.motion = what, r.file = std::move(file);
  return r;
}

// The reconstructed drive between the route's start and end (summary.json's t_start_s, t_end_s).
planner::VehicleMotion reconstructed_motion(const output::RunDirectory& dir) {
  const fs::path csv = dir.path() / "reconstructed.csv";
  const core::NumericCsv table = core::read_numeric_csv(csv, {"t", "heading", "ax", "ay"});
  double start = -HUGE_VAL, end = HUGE_VAL;
  if (fs::exists(dir.summary_json())) {
    const nlohmann::json summary = read_json_file(dir.summary_json().string());
    const JsonFields f(summary, dir.summary_json().string(), "");
    start = f.number("t_start_s", start), end = f.number("t_end_s", end);
  }
  std::vector<double> t, heading, ax, ay;
  for (std::size_t k = 0; k < table.rows.size(); ++k) {
    const std::vector<double>& row = table.rows[k];
    const double time = row[table.index("t")];
    if (time < start || time > end) continue;
    if (!t.empty() && !(time > t.back()))
      throw InputError(csv.string(), "row " + std::to_string(table.lines[k]) + ", column t", number_text(time),
                       "time must increase");
    t.push_back(time), heading.push_back(row[table.index("heading")]);
    ax.push_back(row[table.index("ax")]), ay.push_back(row[table.index("ay")]);
  }
  if (t.size() < 2) throw InputError(csv.string(), "", "", "fewer than two samples of the drive");
  return planner::planar_motion(t, heading, ax, ay);
}

}  // namespace

void check_head_motion(const planner::HeadMotion& motion, int laps, const std::string& source,
                       const std::function<std::string(std::size_t)>& sample, const std::string& laps_source) {
  if (laps < 1 || laps > 100000)
    throw InputError(laps_source, "repeat", std::to_string(laps), "must be between 1 and 100000 laps");
  if (motion.size() < 2)
    throw InputError(source, "", std::to_string(motion.size()) + " samples", "a motion needs at least two");
  for (std::size_t k = 0; k < motion.size(); ++k) {
    const Eigen::Vector3d &f = motion.specific_force[k], &w = motion.angular_velocity[k];
    if (!std::isfinite(motion.t[k]) || !f.allFinite() || !w.allFinite())
      throw InputError(source, sample(k), "", "holds a value that is not a finite number");
    if (k > 0 && !(motion.t[k] > motion.t[k - 1]))
      throw InputError(source, sample(k) + ", column t", number_text(motion.t[k]), "time must increase");
    // stableNorm: |(1e308, 0, 0)| is 1e308, where norm() squares it to inf.
    if (f.stableNorm() > 1000.0)
      throw InputError(source, sample(k) + ", columns fx, fy, fz", number_text(f.stableNorm()), "is above 1000 m/s^2");
    if (w.stableNorm() > 100.0)
      throw InputError(source, sample(k) + ", columns wx, wy, wz", number_text(w.stableNorm()), "is above 100 rad/s");
  }
  const double lap = lap_duration(motion.t);
  if (lap > kMaxDuration)  // one lap already: the motion is at fault, not the laps
    throw InputError(source, "t", number_text(motion.t.back()),
                     "one lap of this motion (its span and one sample interval) lasts " + core::fixed(lap / 3600.0, 1) +
                         " h; at most 48 h");
  if (lap * laps > kMaxDuration)
    throw InputError(laps_source, "repeat", std::to_string(laps),
                     "makes " + core::fixed(lap * laps / 3600.0, 1) + " h of motion; at most 48 h");
}

Eigen::Vector3d parse_seat(const std::string& text, const std::string& source) {
  Eigen::Vector3d seat;
  std::istringstream in(text);
  char comma1 = 0, comma2 = 0;
  in >> seat.x() >> comma1 >> seat.y() >> comma2 >> seat.z();
  if (!in || comma1 != ',' || comma2 != ',' || !(in >> std::ws).eof() || !seat.allFinite() ||
      seat.cwiseAbs().maxCoeff() > 5.0)
    throw InputError(source, "seat", text, "expected x,y,z in metres from the centre of mass, each within 5 m");
  return seat;
}

SicknessResult sickness_of_run(const fs::path& run_dir, const SicknessSpec& spec) {
  const output::RunDirectory dir(run_dir);
  const std::map<ScoredMotion, fs::path> files = {{ScoredMotion::achieved, dir.achieved_csv()},
                                                  {ScoredMotion::reconstructed, dir.path() / "reconstructed.csv"},
                                                  {ScoredMotion::planned, dir.plan_csv()}};
  ScoredMotion what = ScoredMotion::planned;  // unless another is present; the error names plan.csv when none is
  if (spec.use)
    what = *spec.use;
  else if (fs::exists(files.at(ScoredMotion::achieved)))
    what = ScoredMotion::achieved;
  else if (fs::exists(files.at(ScoredMotion::reconstructed)))
    what = ScoredMotion::reconstructed;
  const std::string name = core::enum_name(scored_motion_names, what);
  const auto file = files.find(what);
  if (file == files.end()) throw InputError(spec.source, "use", name, "expected achieved, planned or reconstructed");
  if (!fs::exists(file->second))
    throw InputError(run_dir.string(), "use", name, "the run directory has no " + file->second.filename().string());
  const planner::VehicleMotion motion = what == ScoredMotion::achieved  ? tracking::achieved_motion(dir.read_log())
                                        : what == ScoredMotion::planned ? planner::planned_motion(dir.read_plan())
                                                                        : reconstructed_motion(dir);
  const planner::HeadMotion head = planner::head_motion(motion, spec.options.seat);
  check_head_motion(
      head, spec.repeat, file->second.string(), [](std::size_t k) { return "sample " + std::to_string(k + 1); },
      spec.source);
  return score(head, spec, what, file->second);
}

SicknessResult sickness_of_motion_file(const fs::path& csv, const SicknessSpec& spec) {
  const std::vector<std::string> columns{"t", "fx", "fy", "fz", "wx", "wy", "wz"};
  const core::NumericCsv table = core::read_numeric_csv(csv, columns);
  std::vector<std::size_t> c;
  for (const std::string& name : columns) c.push_back(table.index(name));
  planner::HeadMotion motion;
  for (const std::vector<double>& row : table.rows)
    motion.add(row[c[0]], {row[c[1]], row[c[2]], row[c[3]]}, {row[c[4]], row[c[5]], row[c[6]]});
  check_head_motion(
      motion, spec.repeat, csv.string(), [&](std::size_t k) { return "row " + std::to_string(table.lines[k]); },
      spec.source);
  return score(motion, spec, ScoredMotion::head, csv);
}

nlohmann::json sickness_json(const SicknessResult& r, const SicknessSpec& spec) {
  nlohmann::json at = nlohmann::json::object();
  for (const auto& [minutes, msi] : r.summary.msi_at_min) at[std::to_string(minutes)] = msi;
  const Eigen::Vector3d& seat = spec.options.seat;
  nlohmann::json j = {{"model", planner::to_string(spec.options.model)},
                      {"motion", core::enum_name(scored_motion_names, r.motion)},
                      {"source", r.file.string()},
                      {"laps", spec.repeat},
                      {"duration_s", r.summary.duration},
                      {"msi_final", r.summary.msi_final},
                      {"msi_peak", r.summary.msi_peak},
                      {"msi_at_min", at}};
  if (r.motion != ScoredMotion::head) j["seat_m"] = {seat.x(), seat.y(), seat.z()};
  return j;
}

void write_sickness(const fs::path& out, const SicknessResult& r, const SicknessSpec& spec, const fs::path& summary) {
  output::prepare_directory(out);
  core::CsvTable table(
      {"t", "msi", "conflict", "sensed_x", "sensed_y", "sensed_z", "internal_x", "internal_y", "internal_z"});
  for (std::size_t k = 0; k < r.trace.t.size(); ++k) {
    const Eigen::Vector3d &v = r.trace.sensed_vertical[k], &h = r.trace.internal_vertical[k];
    table.add_row({r.trace.t[k], r.trace.msi[k], r.trace.conflict[k], v.x(), v.y(), v.z(), h.x(), h.y(), h.z()});
  }
  const nlohmann::json j = sickness_json(r, spec);
  output::FileSet files;
  files.add(out / "sickness.csv", table.text());
  files.add_json(out / "sickness.json", j);
  if (!summary.empty() && fs::exists(summary)) {
    nlohmann::json s = read_json_file(summary.string());
    s["sickness"] = j;
    files.add_json(summary, s);
  }
  files.commit();
}

std::string brief_report(const SicknessResult& r, const SicknessSpec& spec) {
  std::string s = "sickness      " + std::string(planner::to_string(spec.options.model)) + " on the " +
                  core::enum_name(scored_motion_names, r.motion) + " motion (" + r.file.string() + ")" +
                  (spec.repeat > 1 ? ", " + std::to_string(spec.repeat) + " laps" : "") + ": " +
                  core::fixed(r.summary.duration / 60.0, 1) + " min\n" + "MSI           final " +
                  core::fixed(r.summary.msi_final, 2) + " %, peak " + core::fixed(r.summary.msi_peak, 2) + " %";
  for (const auto& [minutes, msi] : r.summary.msi_at_min)
    s += "; " + std::to_string(minutes) + " min " + core::fixed(msi, 2) + " %";
  return s + "\n";
}

}  // namespace calmride::app
