#pragma once
// Figures and markdown tables from a sweep's results (the paper's studies):
// the integral MS/MA comfort-time trade-off and their differences at equal
// travel time, and the receding-horizon configurations against the integral
// planner, with step times against the real-time threshold.
#include "calmride/output/files.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <vector>

namespace calmride::app::sweep {

struct ReportFiles {
  int runs = 0;
  std::vector<std::filesystem::path> files;
};

ReportFiles write_report(const std::filesystem::path& results_dir, const std::filesystem::path& out_dir);

// A drive (travel time, D_MS, D_MA) against the integral planners' trade-off
// curves in a sweep's results: the figure staged in `files` as `figure`, and per
// objective the planner's D at the drive's travel time (null outside the curve).
nlohmann::json compare_drive(const std::filesystem::path& results_dir, double travel_time, double d_ms, double d_ma,
                             const std::filesystem::path& figure, output::FileSet& files);

}  // namespace calmride::app::sweep
