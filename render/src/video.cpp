#include "calmride/render/video.hpp"

#include "calmride/core/interpolate.hpp"

#include "calmride/output/files.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <cairo-pdf.h>
#include <cairo-svg.h>

#include <chrono>
#include <set>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <unistd.h>

namespace calmride::render {
namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

constexpr double kBandTop = 0.72;  // the plots cover the frame below this fraction of its height

Series series(const std::string& label, const std::vector<double>& t, const std::vector<double>& y, Colour c, double width,
              bool dashed = false) {
  return {label, t, y, c, width, dashed};
}

// The four overlay panels: a_x, a_y (with weighted), speed, lateral offset.
std::vector<Panel> overlay_panels(const RunData& run) {
  const TimeSeries& p = run.planned;
  const TimeSeries& a = run.achieved;
  const bool tracked = !a.t.empty();
  std::vector<Panel> panels(4);
  panels[0] = {"longitudinal acceleration", "t (s)", "a_x (m/s²)", {}, true};
  panels[1] = {"lateral acceleration", "t (s)", "a_y (m/s²)", {}, true};
  panels[2] = {"speed", "t (s)", "v (m/s)", {}, true};
  panels[3] = {"lateral offset", "t (s)", "y (m, + left)", {}, true};
  if (tracked) {
    panels[0].series.push_back(series("achieved", a.t, a.ax, palette::achieved, 1.0));
    panels[1].series.push_back(series("achieved", a.t, a.ay, palette::achieved, 1.0));
    panels[2].series.push_back(series("achieved", a.t, a.v, palette::achieved, 1.6));
    if (!a.offset.empty()) panels[3].series.push_back(series("achieved", a.t, a.offset, palette::achieved, 1.6));
  }
  panels[0].series.push_back(series("planned", p.t, p.ax, palette::planned, 1.8));
  panels[0].series.push_back(series("planned, weighted", p.t, p.ax_w, palette::planned, 1.4, true));
  panels[1].series.push_back(series("planned", p.t, p.ay, palette::planned, 1.8));
  panels[1].series.push_back(series("planned, weighted", p.t, p.ay_w, palette::planned, 1.4, true));
  panels[2].series.push_back(series("planned", p.t, p.v, palette::planned, 1.8));
  panels[3].series.push_back(series("planned", p.t, p.offset, palette::planned, 1.8));
  return panels;
}

double value_at(const std::vector<double>& t, const std::vector<double>& y, double time) {
  if (t.empty()) return 0.0;
  return y[core::bracket(t, time).lower];  // held from sample to sample
}

bool program_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  std::string dir;
  while (std::getline(ss, dir, ':'))
    if (!dir.empty() && ::access((std::filesystem::path(dir) / name).c_str(), X_OK) == 0) return true;
  return false;
}

}  // namespace

FrameComposer::FrameComposer(const RunData& run, OffscreenContext& context, CameraKind camera)
    : run_(run), context_(context), kind_(camera), scene_(std::make_unique<SceneRenderer>(run)) {
  const Rect band = overlay_band();
  band_ = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, static_cast<int>(band.w), static_cast<int>(band.h));
  cairo_t* cr = cairo_create(band_);
  cairo_set_source_rgba(cr, 1.0, 1.0, 1.0, 0.88);
  cairo_paint(cr);
  const std::vector<Panel> panels = overlay_panels(run);
  const double font = std::max(9.0, band.h / 16.0);
  const double w = band.w / static_cast<double>(panels.size());
  for (std::size_t i = 0; i < panels.size(); ++i) {
    PanelFrame f = draw_panel(cr, panels[i], {w * static_cast<double>(i), 0.0, w, band.h}, font);
    f.area.y += band.y;  // to frame coordinates
    panels_.push_back(f);
  }
  cairo_destroy(cr);
  cairo_surface_flush(band_);
}

FrameComposer::~FrameComposer() {
  if (band_) cairo_surface_destroy(band_);
}

Rect FrameComposer::overlay_band() const {
  const double top = std::round(kBandTop * context_.height());
  return {0.0, top, static_cast<double>(context_.width()), context_.height() - top};
}

void FrameComposer::compose(double t, double dt) {
  const VehiclePose pose = run_.pose_at(t);
  if (dt <= 0.0) {
    smoothed_heading_ = pose.heading;
  } else {  // first-order lag, 0.35 s: the chase camera swings smoothly through turns
    smoothed_heading_ += (1.0 - std::exp(-dt / 0.35)) * std::remainder(pose.heading - smoothed_heading_, core::kTwoPi);
  }
  const int w = context_.width(), h = context_.height();
  camera_ = camera_for(kind_, run_, pose, smoothed_heading_, double(w) / double(h));
  const auto start = Clock::now();
  scene_->draw(pose, camera_, w, h);
  const auto drawn = Clock::now();
  scene_s_ += seconds(start, drawn);

  cairo_surface_t* frame = cairo_image_surface_create_for_data(context_.mutable_pixels(), CAIRO_FORMAT_ARGB32, w, h, 4 * w);
  cairo_t* cr = cairo_create(frame);
  const Rect band = overlay_band();
  cairo_set_source_surface(cr, band_, band.x, band.y);
  cairo_paint(cr);
  for (const PanelFrame& f : panels_) draw_cursor(cr, f, t, {0.85, 0.1, 0.1, 0.9});

  // Text panel, top left.
  const double font = std::max(10.0, h / 40.0);
  const double d_ms = run_.achieved.t.empty() ? value_at(run_.planned.t, run_.planned.d_ms, t) : value_at(run_.achieved.t, run_.achieved.d_ms, t);
  char lines[4][96];
  std::snprintf(lines[0], sizeof lines[0], "t %6.2f s   v %5.1f km/h", t, pose.speed * 3.6);
  std::snprintf(lines[1], sizeof lines[1], "D_MS so far %7.2f m²/s³ (%s)", d_ms, run_.achieved.t.empty() ? "planned" : "achieved");
  std::snprintf(lines[2], sizeof lines[2], "lateral error %+6.3f m", pose.lat_error);
  std::snprintf(lines[3], sizeof lines[3], "%s, %s", run_.plan.scenario.c_str(), run_.name.c_str());
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, 0.5 * font, 0.5 * font, 19.0 * font, 5.4 * font);
  cairo_fill(cr);
  cairo_select_font_face(cr, "DejaVu Sans Mono", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, font);
  cairo_set_source_rgba(cr, palette::text.r, palette::text.g, palette::text.b, 1.0);
  int row = 0;
  for (int i = 0; i < 4; ++i) {
    if (i == 2 && !run_.log) continue;  // no tracking error without a closed-loop log
    cairo_move_to(cr, 1.0 * font, (1.7 + 1.2 * row++) * font);
    cairo_show_text(cr, lines[i]);
  }
  cairo_destroy(cr);
  cairo_surface_flush(frame);
  cairo_surface_destroy(frame);
  overlay_s_ += seconds(drawn, Clock::now());
}

void check_video_options(const VideoOptions& o, const RunData& run) {
  if (o.width < 16 || o.height < 16 || o.width > 7680 || o.height > 4320)
    throw InputError(o.source, "width/height", std::to_string(o.width) + "x" + std::to_string(o.height), "frame size must be within 16x16 and 7680x4320");
  if (!o.mp4.empty() && (o.width % 2 || o.height % 2))
    throw InputError(o.source, "width/height", std::to_string(o.width) + "x" + std::to_string(o.height),
                     "H.264 with yuv420p needs an even width and height");
  if (!(o.fps > 0.0) || o.fps > 240.0) throw InputError(o.source, "fps", number_text(o.fps), "must be within (0, 240]");
  const double start = o.start.value_or(0.0), end = o.end.value_or(run.duration());
  if (start < 0.0 || !(end >= start) || start > run.duration())
    throw InputError(o.source, "start/end", number_text(start) + ".." + number_text(end),
                     "needs 0 <= start <= end and start within the run (" + number_text(run.duration()) + " s)");
  if (o.mp4.empty() && o.frames_dir.empty()) throw InputError(o.source, "mp4", "", "give an MP4 file and/or a frames directory");
  if (!o.mp4.empty()) {
    if (o.mp4.extension() != ".mp4") throw InputError(o.source, "mp4", o.mp4.string(), "the video file must end in .mp4");
    if (!program_on_path("ffmpeg")) throw InputError(o.source, "mp4", o.mp4.string(), "needs the ffmpeg program, which is not on PATH");
    const std::filesystem::path dir = o.mp4.has_parent_path() ? o.mp4.parent_path() : ".";
    try {
      output::prepare_directory(dir);
    } catch (const output::OutputError& e) {
      throw InputError(o.source, "mp4", o.mp4.string(), e.what());
    }
  }
  if (!o.frames_dir.empty()) {
    try {
      output::prepare_directory(o.frames_dir);
    } catch (const output::OutputError& e) {
      throw InputError(o.source, "frames_dir", o.frames_dir.string(), e.what());
    }
  }
}

VideoStats render_video(const RunData& run, const VideoOptions& o, const std::function<void(int, int)>& progress) {
  check_video_options(o, run);
  const auto t_start = Clock::now();
  VideoStats stats;
  const std::unique_ptr<OffscreenContext> context = create_offscreen_context(o.width, o.height);
  FrameComposer composer(run, *context, o.camera);
  const double start = o.start.value_or(0.0), end = std::min(o.end.value_or(run.duration()), run.duration());
  const int frames = std::max(1, static_cast<int>(std::floor((end - start) * o.fps + 1e-9)) + 1);

  FILE* pipe = nullptr;
  std::filesystem::path partial;
  if (!o.mp4.empty()) {
    partial = o.mp4.parent_path() / (o.mp4.stem().string() + ".partial.mp4");
    const std::string command = "ffmpeg -hide_banner -loglevel error -y -f rawvideo -pix_fmt bgra -s " + std::to_string(o.width) +
                                "x" + std::to_string(o.height) + " -r " + number_text(o.fps) +
                                " -i - -c:v libx264 -preset veryfast -crf 20 -pix_fmt yuv420p -threads 1 -movflags +faststart \"" +
                                partial.string() + "\"";
    pipe = ::popen(command.c_str(), "w");
    if (!pipe) throw std::runtime_error("cannot start ffmpeg");
  }
  for (int i = 0; i < frames; ++i) {
    const double t = start + i / o.fps;
    composer.compose(t, i == 0 ? 0.0 : 1.0 / o.fps);
    const auto b = Clock::now();
    if (pipe && std::fwrite(context->pixels(), 4, static_cast<std::size_t>(o.width) * o.height, pipe) !=
                    static_cast<std::size_t>(o.width) * o.height) {
      ::pclose(pipe);
      std::filesystem::remove(partial);
      throw std::runtime_error("ffmpeg stopped accepting frames");
    }
    if (!o.frames_dir.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06d.png", i + 1);
      const std::filesystem::path file = o.frames_dir / name, temp = o.frames_dir / (std::string(".") + name + ".tmp");
      cairo_surface_t* s = cairo_image_surface_create_for_data(context->mutable_pixels(), CAIRO_FORMAT_ARGB32, o.width, o.height, 4 * o.width);
      const cairo_status_t status = cairo_surface_write_to_png(s, temp.c_str());
      cairo_surface_destroy(s);
      if (status != CAIRO_STATUS_SUCCESS) throw output::OutputError(file.string() + ": cannot write PNG");
      std::filesystem::rename(temp, file);
    }
    stats.encode_s += seconds(b, Clock::now());
    ++stats.frames;
    if (progress) progress(i + 1, frames);
  }
  if (pipe) {
    const auto a = Clock::now();
    const int status = ::pclose(pipe);
    stats.encode_s += seconds(a, Clock::now());
    if (status != 0) {
      std::filesystem::remove(partial);
      throw std::runtime_error("ffmpeg failed (exit status " + std::to_string(status) + ")");
    }
    std::filesystem::rename(partial, o.mp4);
  }
  stats.scene_s = composer.scene_seconds();
  stats.overlay_s = composer.overlay_seconds();
  stats.total_s = seconds(t_start, Clock::now());
  return stats;
}

void write_page(const std::vector<Panel>& panels, const std::string& title, const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  const double page_w = 595.0, page_h = 842.0, scale = ext == ".png" ? 200.0 / 72.0 : 1.0;
  const std::filesystem::path temp = path.parent_path() / ("." + path.filename().string() + ".tmp");
  cairo_surface_t* surface = nullptr;
  if (ext == ".png") surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, int(page_w * scale), int(page_h * scale));
  else if (ext == ".svg") surface = cairo_svg_surface_create(temp.c_str(), page_w, page_h);
  else if (ext == ".pdf") surface = cairo_pdf_surface_create(temp.c_str(), page_w, page_h);
  else throw InputError(path.string(), "extension", ext, "expected png, svg or pdf");
  cairo_t* cr = cairo_create(surface);
  cairo_scale(cr, scale, scale);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 11.0);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.12);
  cairo_text_extents_t extents;
  cairo_text_extents(cr, title.c_str(), &extents);
  if (extents.width > page_w - 60.0) cairo_set_font_size(cr, 11.0 * (page_w - 60.0) / extents.width);  // fit the page
  cairo_move_to(cr, 40.0, 28.0);
  cairo_show_text(cr, title.c_str());
  const double top = 38.0, height = (page_h - top - 20.0) / static_cast<double>(panels.size());
  for (std::size_t i = 0; i < panels.size(); ++i) draw_panel(cr, panels[i], {30.0, top + height * static_cast<double>(i), page_w - 50.0, height - 4.0}, 8.0);
  cairo_destroy(cr);
  cairo_surface_flush(surface);
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  if (ext == ".png") status = cairo_surface_write_to_png(surface, temp.c_str());
  cairo_surface_finish(surface);
  if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) throw output::OutputError(path.string() + ": cannot write the figure");
  std::filesystem::rename(temp, path);
}

void write_figure(const std::vector<RunData>& runs, const std::filesystem::path& path) {
  const Colour colours[][2] = {{palette::planned, palette::achieved}, {palette::third, palette::fourth},
                               {{0.6, 0.6, 0.1, 1}, {0.1, 0.6, 0.6, 1}}, {{0.4, 0.4, 0.4, 1}, {0.0, 0.0, 0.0, 1}}};
  const bool compare = runs.size() > 1;
  // Legend tags: "ms integral" style when that tells the runs apart, else the directory names.
  std::vector<std::string> tags;
  for (const RunData& run : runs) tags.push_back(std::string(planner::to_string(run.plan.objective)) + " " + run.plan.mode);
  if (std::set<std::string>(tags.begin(), tags.end()).size() != tags.size())
    for (std::size_t r = 0; r < runs.size(); ++r) tags[r] = runs[r].name;
  std::vector<Panel> panels = {{"speed", "t (s)", "v (m/s)", {}, true},
                               {"longitudinal acceleration", "t (s)", "a_x (m/s²)", {}, true},
                               {"lateral acceleration", "t (s)", "a_y (m/s²)", {}, true},
                               {"frequency-weighted accelerations (planned)", "t (s)", "a_w (m/s²)", {}, true},
                               {"lateral offset from the lane centre", "t (s)", "y (m, + left)", {}, true},
                               {"lateral tracking error", "t (s)", "e_y (m)", {}, true},
                               {"friction use (largest wheel)", "t (s)", "|F| / (μ F_z)", {}, true}};
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const RunData& run = runs[r];
    const Colour plan_c = colours[r % 4][0], real_c = colours[r % 4][1];
    const std::string tag = compare ? tags[r] + ": " : "";
    const TimeSeries &p = run.planned, &a = run.achieved;
    panels[0].series.push_back(series(tag + "planned", p.t, p.v, plan_c, 1.6));
    panels[1].series.push_back(series(tag + "planned", p.t, p.ax, plan_c, 1.4));
    panels[2].series.push_back(series(tag + "planned", p.t, p.ay, plan_c, 1.4));
    panels[3].series.push_back(series(tag + "a_x,w", p.t, p.ax_w, plan_c, 1.4));
    panels[3].series.push_back(series(tag + "a_y,w", p.t, p.ay_w, plan_c, 1.4, true));
    panels[4].series.push_back(series(tag + "planned", p.t, p.offset, plan_c, 1.4));
    if (!a.t.empty()) {
      panels[0].series.push_back(series(tag + "achieved", a.t, a.v, real_c, 1.0));
      panels[1].series.push_back(series(tag + "achieved", a.t, a.ax, real_c, 0.8));
      panels[2].series.push_back(series(tag + "achieved", a.t, a.ay, real_c, 0.8));
      if (!a.offset.empty()) panels[4].series.push_back(series(tag + "achieved", a.t, a.offset, real_c, 1.0));
      panels[5].series.push_back(series(tag + "achieved", a.t, a.lat_error, real_c, 1.0));
      panels[6].series.push_back(series(tag + "achieved", a.t, a.friction_use, real_c, 1.0));
    }
  }
  panels.erase(std::remove_if(panels.begin(), panels.end(), [](const Panel& p) { return p.series.empty(); }), panels.end());

  std::string title = runs.front().plan.scenario + ": ";
  for (std::size_t r = 0; r < runs.size(); ++r)
    title += (r ? " vs " : "") + runs[r].name + (compare ? "" : std::string(" (") + planner::to_string(runs[r].plan.objective) + ", " + runs[r].plan.mode + ")");
  write_page(panels, title, path);
}

void write_fusion_figure(const drives::DriveLog& log, const drives::Reconstruction& fused, const std::filesystem::path& path) {
  std::vector<double> gx, gy, gt, gs;
  for (const drives::DriveLog::GpsFix& f : log.gps)
    if (f.valid) gx.push_back(f.x), gy.push_back(f.y), gt.push_back(f.t), gs.push_back(f.speed);
  std::vector<double> it, iax, iay, speed;
  for (const drives::DriveLog::ImuSample& s : log.imu) it.push_back(s.t), iax.push_back(s.ax), iay.push_back(s.ay);
  for (std::size_t i = 0; i < fused.t.size(); ++i) speed.push_back(std::hypot(fused.vx[i], fused.vy[i]));
  Series gps_points = series("GPS fixes (valid)", gx, gy, palette::achieved, 0.8);
  std::vector<Panel> panels = {
      {"path: east (m) vs north (m)", "x (m)", "y (m)",
       {gps_points, series("IMU dead reckoning", fused.dead_reckoning_x, fused.dead_reckoning_y, palette::fourth, 1.0, true),
        series("fused (Kalman)", fused.x, fused.y, palette::planned, 1.4)}, true},
      {"speed", "t (s)", "v (m/s)", {series("GPS", gt, gs, palette::achieved, 1.0), series("fused", fused.t, speed, palette::planned, 1.4)}, true},
      {"longitudinal acceleration", "t (s)", "a_x (m/s²)",
       {series("IMU", it, iax, palette::achieved, 0.6), series("fused", fused.t, fused.ax, palette::planned, 1.2)}, true},
      {"lateral acceleration", "t (s)", "a_y (m/s²)",
       {series("IMU", it, iay, palette::achieved, 0.6), series("fused", fused.t, fused.ay, palette::planned, 1.2)}, true}};
  write_page(panels, "human drive: raw (GPS, IMU) vs fused", path);
}

}  // namespace calmride::render
