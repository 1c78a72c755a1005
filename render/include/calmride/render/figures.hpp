#pragma once
// Static figures: pages of stacked plot panels as PNG, SVG or PDF.
#include "calmride/render/plot.hpp"
#include "calmride/render/run_data.hpp"
#include "calmride/drives/drive_log.hpp"
#include "calmride/scenarios/route.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace calmride::render {

// One A4 portrait page of stacked panels (PDF and SVG at 595 x 842 pt, PNG at
// 200 dpi, by the extension), written to a temporary file and renamed.
// `heights`: the panels' relative heights (default: equal).
void write_page(const std::vector<Panel>& panels, const std::string& title, const std::filesystem::path& path,
                const std::vector<double>& heights = {});
// The same page's bytes, for a file that must appear with others (output::FileSet).
std::string page_bytes(const std::vector<Panel>& panels, const std::string& title, const std::filesystem::path& path,
                       const std::vector<double>& heights = {});

// Writes the figure of the runs' motion profiles (speed, a_x, a_y, weighted
// accelerations, lateral offset, predicted sickness, and with logs: lateral error, friction use) to
// `path`; the format follows its extension: .png, .svg or .pdf.
void write_figure(const std::vector<RunData>& runs, const std::filesystem::path& path);

// The route: a map (equal scale) of the centre line, lane edges and the
// planner's lateral bounds, every 10th station, the turns and roundabouts
// labelled; below it the speed bounds and the curvature along s.
void write_route_figure(const scenarios::Route& route, const std::filesystem::path& path);

// The human-drive figure, raw vs fused: GPS fixes, IMU dead reckoning and the
// fused path in the plane; GPS and fused speed; IMU and fused accelerations.
void write_fusion_figure(const drives::DriveLog& log, const drives::Reconstruction& fused,
                         const std::filesystem::path& path);
// Its bytes in the format of `path`'s extension (nothing written).
std::string fusion_figure(const drives::DriveLog& log, const drives::Reconstruction& fused,
                          const std::filesystem::path& path);

}  // namespace calmride::render
