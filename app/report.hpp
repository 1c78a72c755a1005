#pragma once
// Figures and markdown tables from a sweep's results (the paper's studies):
// the integral MS/MA comfort-time trade-off and their differences at equal
// travel time, and the receding-horizon configurations against the integral
// planner, with step times against the real-time threshold.
#include <filesystem>
#include <vector>

namespace calmride::sweep {

struct ReportFiles {
  int runs = 0;
  std::vector<std::filesystem::path> files;
};

ReportFiles write_report(const std::filesystem::path& results_dir, const std::filesystem::path& out_dir);

}  // namespace calmride::sweep
