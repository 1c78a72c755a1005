#include "calmride/render/video.hpp"

#include "internal/draw.hpp"

#include "calmride/core/interpolate.hpp"

#include "calmride/output/files.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <sys/stat.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <iterator>
#include <vector>

extern char** environ;

namespace calmride::render {
namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

constexpr double kBandTop = 0.72;  // the plots cover the frame below this fraction of its height

using internal::series;

// The four overlay panels: a_x, a_y (with weighted), speed, lateral offset.
std::vector<Panel> overlay_panels(const RunData& run) {
  const TimeSeries& p = run.planned;
  const TimeSeries& a = run.achieved;
  const bool tracked = !a.t.empty();
  std::vector<Panel> panels(4);
  panels[0] = {"longitudinal acceleration", "t (s)", "a_x (m/s²)", {}, true};
  panels[1] = {"lateral acceleration", "t (s)", "a_y (m/s²)", {}, true};
  panels[2] = {"speed", "t (s)", "v (km/h)", {}, true};  // the unit of the text panel
  panels[3] = {"lateral offset", "t (s)", "y (m, + left)", {}, true};
  auto km_h = [](std::vector<double> v) {
    for (double& x : v) x *= 3.6;
    return v;
  };
  // Planned first, achieved drawn over it (as in the static figures).
  panels[0].series.push_back(series("planned", p.t, p.ax, palette::planned, 1.8));
  panels[0].series.push_back(series("planned, weighted", p.t, p.ax_w, palette::planned, 1.4, true));
  panels[1].series.push_back(series("planned", p.t, p.ay, palette::planned, 1.8));
  panels[1].series.push_back(series("planned, weighted", p.t, p.ay_w, palette::planned, 1.4, true));
  panels[2].series.push_back(series("planned", p.t, km_h(p.v), palette::planned, 1.8));
  panels[3].series.push_back(series("planned", p.t, p.offset, palette::planned, 1.8));
  if (tracked) {
    panels[0].series.push_back(series("achieved", a.t, a.ax, palette::achieved, 1.0));
    panels[1].series.push_back(series("achieved", a.t, a.ay, palette::achieved, 1.0));
    panels[2].series.push_back(series("achieved", a.t, km_h(a.v), palette::achieved, 1.6));
    if (!a.offset.empty()) panels[3].series.push_back(series("achieved", a.t, a.offset, palette::achieved, 1.6));
  }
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

// The encoder's temporary's name beside `mp4`, as a mkstemps template: the six X
// become a unique suffix, the ".mp4" (4 characters) stays. Its length bounds the
// video's own name (a file name holds at most 255 bytes).
std::string partial_template(const std::filesystem::path& mp4) {
  return "." + mp4.stem().string() + ".partial.XXXXXX.mp4";
}
constexpr std::size_t kMaxFileName = 255;

// An ffmpeg process encoding raw BGRA frames to H.264 into partial_template(mp4)
// (created by mkstemps: an unpredictable name, never a planted link; ffmpeg writes
// it through the inherited descriptor, /proc/self/fd/N, so a name swapped in the
// meantime is not followed either); finish() waits for it and renames the file into place. Destroyed unfinished
// (a frame failed), it closes the pipe, reaps ffmpeg and removes the partial
// file. ffmpeg is started with an argument vector, no shell: paths are never
// interpreted (a `$(...)` or a quote in --out is just part of the name), and the
// output goes through ffmpeg's file: protocol so no name is read as an option or
// another protocol. Its stderr goes to a temporary file, quoted in errors.
class FfmpegPipe {
 public:
  FfmpegPipe(const std::filesystem::path& mp4, int width, int height, double fps)
      : mp4_(mp4), frame_bytes_(4 * static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    // mkstemp's template: it replaces the XXXXXX with a unique suffix and creates the file.
    std::string log_name = (std::filesystem::temp_directory_path() / "calmride-ffmpeg-XXXXXX").string();
    const int log_fd = ::mkstemp(log_name.data());
    if (log_fd < 0)
      throw std::runtime_error("cannot create a log file for ffmpeg in " +
                               std::filesystem::temp_directory_path().string());
    ::close(log_fd);
    log_ = log_name;
    const std::filesystem::path dir = mp4.has_parent_path() ? mp4.parent_path() : std::filesystem::path(".");
    std::string partial_name = (dir / partial_template(mp4)).string();
    const int partial_fd = ::mkstemps(partial_name.data(), 4);
    if (partial_fd < 0) {
      std::filesystem::remove(log_);
      throw std::runtime_error("cannot create the video's temporary file beside " + mp4.string());
    }
    partial_ = partial_name;
    ::fchmod(partial_fd, static_cast<mode_t>(output::created_file_mode()));  // mkstemps makes it 0600
    const std::vector<std::string> args = {"ffmpeg",
                                           "-nostdin",
                                           "-hide_banner",
                                           "-loglevel",
                                           "error",
                                           "-y",
                                           "-f",
                                           "rawvideo",
                                           "-pix_fmt",
                                           "bgra",
                                           "-s",
                                           std::to_string(width) + "x" + std::to_string(height),
                                           "-r",
                                           number_text(fps),
                                           "-i",
                                           "pipe:0",
                                           "-c:v",
                                           "libx264",
                                           "-preset",
                                           "veryfast",
                                           "-crf",
                                           "20",
                                           "-pix_fmt",
                                           "yuv420p",
                                           "-threads",
                                           "1",
                                           "-movflags",
                                           "+faststart",
                                           "-f",
                                           "mp4",  // the name says nothing: a descriptor
                                           "file:/proc/self/fd/" + std::to_string(partial_fd)};
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("cannot create a pipe to ffmpeg");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[1]);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_.c_str(), O_WRONLY | O_TRUNC, 0600);
    const int spawned = ::posix_spawnp(&pid_, "ffmpeg", &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[0]);
    ::close(partial_fd);  // ffmpeg holds its own copy
    if (spawned != 0) {
      ::close(fds[1]);
      std::filesystem::remove(log_);
      std::filesystem::remove(partial_);
      throw std::runtime_error("cannot start ffmpeg");
    }
    fd_ = fds[1];
    // An ffmpeg that exits early must fail a write (EPIPE), not kill us with SIGPIPE.
    previous_sigpipe_ = std::signal(SIGPIPE, SIG_IGN);
  }
  FfmpegPipe(const FfmpegPipe&) = delete;
  FfmpegPipe& operator=(const FfmpegPipe&) = delete;
  ~FfmpegPipe() {
    if (fd_ >= 0) {
      wait_for_exit();
      std::error_code ignored;
      std::filesystem::remove(partial_, ignored);
    }
    std::error_code ignored;
    std::filesystem::remove(log_, ignored);
    std::signal(SIGPIPE, previous_sigpipe_);
  }

  void write(const unsigned char* bgra) {
    std::size_t done = 0;
    while (done < frame_bytes_) {
      const ssize_t n = ::write(fd_, bgra + done, frame_bytes_ - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw std::runtime_error("ffmpeg stopped accepting frames" + log_excerpt());
      done += static_cast<std::size_t>(n);
    }
  }

  void finish() {
    const int status = wait_for_exit();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::filesystem::remove(partial_);
      throw std::runtime_error("ffmpeg failed (exit status " +
                               std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")" + log_excerpt());
    }
    std::filesystem::rename(partial_, mp4_);
  }

 private:
  // Closes ffmpeg's input and waits for it; its wait status.
  int wait_for_exit() {
    ::close(fd_);
    fd_ = -1;
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {}
    return status;
  }
  // The start of ffmpeg's stderr, for messages.
  std::string log_excerpt() const {
    std::ifstream in(log_);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.size() > 400) text = text.substr(0, 400) + "...";
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    return text.empty() ? "" : ": " + text;
  }

  std::filesystem::path mp4_, partial_, log_;
  std::size_t frame_bytes_;
  pid_t pid_ = -1;
  int fd_ = -1;  // write end of ffmpeg's stdin
  void (*previous_sigpipe_)(int) = SIG_DFL;
};

std::string frame_name(int index) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06d.png", index);
  return name;
}

// Frame i (1-based) of the PNG sequence, written to a temporary name and renamed.
void write_frame_png(const std::filesystem::path& dir, int index, unsigned char* pixels, int width, int height) {
  const std::filesystem::path file = dir / frame_name(index);
  std::string bytes;
  const cairo_status_t status = cairo_surface_write_to_png_stream(
      internal::surface_over(pixels, width, height, 4 * width).get(), internal::append_to_string, &bytes);
  if (status != CAIRO_STATUS_SUCCESS) throw output::OutputError(file.string() + ": cannot write PNG");
  output::write_file_atomic(file, bytes);
}

// Frames from start to end at fps, both ends included.
int frame_count(const RunData& run, const VideoOptions& o) {
  const double start = o.start.value_or(0.0), end = std::min(o.end.value_or(run.duration()), run.duration());
  return std::max(1, static_cast<int>(std::floor((end - start) * o.fps + 1e-9)) + 1);
}

}  // namespace

FrameComposer::FrameComposer(const RunData& run, OffscreenContext& context, CameraKind camera)
    : run_(run), context_(context), kind_(camera), scene_(std::make_unique<SceneRenderer>(run)) {
  const Rect band = overlay_band();
  const int band_w = static_cast<int>(band.w), band_h = static_cast<int>(band.h);
  band_stride_ = cairo_format_stride_for_width(CAIRO_FORMAT_ARGB32, band_w);
  band_pixels_.assign(static_cast<std::size_t>(band_stride_) * static_cast<std::size_t>(band_h), 0);
  const internal::Surface surface = internal::surface_over(band_pixels_.data(), band_w, band_h, band_stride_);
  internal::Context painter(cairo_create(surface.get()));
  cairo_t* cr = painter.get();
  cairo_set_source_rgba(cr, 1.0, 1.0, 1.0, 1.0);  // opaque: no lane markings through the plots
  cairo_paint(cr);
  const std::vector<Panel> panels = overlay_panels(run);
  const double font = std::max(9.0, band.h / 16.0);
  const double w = band.w / static_cast<double>(panels.size());
  for (std::size_t i = 0; i < panels.size(); ++i) {
    PanelFrame f = internal::draw_panel(cr, panels[i], {w * static_cast<double>(i), 0.0, w, band.h}, font);
    f.area.y += band.y;  // to frame coordinates
    panels_.push_back(f);
  }
  painter.reset();
  cairo_surface_flush(surface.get());
}

FrameComposer::~FrameComposer() = default;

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
  scene_->draw(pose, camera_, w, h, t);
  context_.finish();
  const auto drawn = Clock::now();
  scene_s_ += seconds(start, drawn);

  const internal::Surface frame = internal::surface_over(context_.mutable_pixels(), w, h, 4 * w);
  const Rect band = overlay_band();
  const internal::Surface band_surface =
      internal::surface_over(band_pixels_.data(), static_cast<int>(band.w), static_cast<int>(band.h), band_stride_);
  internal::Context painter(cairo_create(frame.get()));
  cairo_t* cr = painter.get();
  cairo_set_source_surface(cr, band_surface.get(), band.x, band.y);
  cairo_paint(cr);
  for (const PanelFrame& f : panels_) internal::draw_cursor(cr, f, t, {0.85, 0.1, 0.1, 0.9});

  // Text panel, top left.
  const double font = std::max(10.0, h / 40.0);
  const TimeSeries& shown = run_.achieved.t.empty() ? run_.planned : run_.achieved;
  const double d_ms = value_at(shown.t, shown.d_ms, t);
  const double msi = shown.msi.empty() ? 0.0 : value_at(shown.msi_t, shown.msi, t);
  char lines[5][96];
  std::snprintf(lines[0], sizeof lines[0], "t %6.2f s   v %5.1f km/h", t, pose.speed * 3.6);
  std::snprintf(lines[1], sizeof lines[1], "D_MS so far %7.2f m²/s³ (%s)", d_ms,
                run_.achieved.t.empty() ? "planned" : "achieved");
  std::snprintf(lines[2], sizeof lines[2], "lateral error %+6.3f m", pose.lat_error);
  std::snprintf(lines[3], sizeof lines[3], "MSI so far %8.4f %% (IN1)", msi);
  std::snprintf(lines[4], sizeof lines[4], "%s, %s", run_.plan.scenario.c_str(), run_.name.c_str());
  std::vector<const char*> shown_lines;
  for (int i = 0; i < 5; ++i)
    if (i != 2 || run_.log) shown_lines.push_back(lines[i]);  // no tracking error without a closed-loop log
  // The box fits its text: measured in the font it is drawn in.
  cairo_select_font_face(cr, "DejaVu Sans Mono", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, font);
  double widest = 0.0;
  for (const char* line : shown_lines) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, line, &e);
    widest = std::max(widest, e.x_advance);
  }
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, 0.5 * font, 0.5 * font, widest + 1.0 * font,
                  (0.6 + 1.2 * static_cast<double>(shown_lines.size())) * font);
  cairo_fill(cr);
  cairo_set_source_rgba(cr, palette::text.r, palette::text.g, palette::text.b, 1.0);
  for (std::size_t row = 0; row < shown_lines.size(); ++row) {
    cairo_move_to(cr, 1.0 * font, (1.7 + 1.2 * static_cast<double>(row)) * font);
    cairo_show_text(cr, shown_lines[row]);
  }
  painter.reset();
  cairo_surface_flush(frame.get());
  overlay_s_ += seconds(drawn, Clock::now());
}

void check_video_options(const VideoOptions& o, const RunData& run) {
  if (o.width < 16 || o.height < 16 || o.width > 7680 || o.height > 4320)
    throw InputError(o.source, "width/height", std::to_string(o.width) + "x" + std::to_string(o.height),
                     "frame size must be within 16x16 and 7680x4320");
  if (!o.mp4.empty() && (o.width % 2 || o.height % 2))
    throw InputError(o.source, "width/height", std::to_string(o.width) + "x" + std::to_string(o.height),
                     "H.264 with yuv420p needs an even width and height");
  if (!(o.fps > 0.0) || o.fps > 240.0) throw InputError(o.source, "fps", number_text(o.fps), "must be within (0, 240]");
  const double start = o.start.value_or(0.0), end = o.end.value_or(run.duration());
  if (start < 0.0 || !(end >= start) || start > run.duration())
    throw InputError(o.source, "start/end", number_text(start) + ".." + number_text(end),
                     "needs 0 <= start <= end and start within the run (" + number_text(run.duration()) + " s)");
  if (o.mp4.empty() && o.frames_dir.empty())
    throw InputError(o.source, "mp4", "", "give an MP4 file and/or a frames directory");
  if (!o.mp4.empty()) {
    if (o.mp4.extension() != ".mp4")
      throw InputError(o.source, "mp4", o.mp4.string(), "the video file must end in .mp4");
    // Before any file system call: a name the system cannot hold fails them with an error of their own.
    const std::size_t overhead = partial_template("").size();  // what the encoder's temporary adds to the stem
    if (o.mp4.stem().string().size() + overhead > kMaxFileName)
      throw InputError(
          o.source, "mp4", o.mp4.filename().string(),
          "the file name is too long (at most " + std::to_string(kMaxFileName - overhead) + " characters before .mp4)");
    std::error_code error;
    if (std::filesystem::is_directory(o.mp4, error))
      throw InputError(o.source, "mp4", o.mp4.string(), "is a directory");
    if (!program_on_path("ffmpeg"))
      throw InputError(o.source, "mp4", o.mp4.string(), "needs the ffmpeg program, which is not on PATH");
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
    for (int i = 1, n = frame_count(run, o); i <= n; ++i)
      if (std::error_code error; std::filesystem::is_directory(o.frames_dir / frame_name(i), error))
        throw InputError(o.source, "frames_dir", (o.frames_dir / frame_name(i)).string(),
                         "is a directory, cannot be replaced by a frame");
  }
}

VideoStats render_video(const RunData& run, const VideoOptions& o, const std::function<void(int, int)>& progress) {
  check_video_options(o, run);
  const auto t_start = Clock::now();
  VideoStats stats;
  const std::unique_ptr<OffscreenContext> context = create_offscreen_context(o.width, o.height, o.gl_backend);
  stats.backend = context->backend();
  FrameComposer composer(run, *context, o.camera);
  const double start = o.start.value_or(0.0);
  const int frames = frame_count(run, o);

  std::optional<FfmpegPipe> pipe;
  if (!o.mp4.empty()) pipe.emplace(o.mp4, o.width, o.height, o.fps);
  for (int i = 0; i < frames; ++i) {
    const double t = start + i / o.fps;
    composer.compose(t, i == 0 ? 0.0 : 1.0 / o.fps);
    const auto b = Clock::now();
    if (pipe) pipe->write(context->pixels());
    if (!o.frames_dir.empty()) write_frame_png(o.frames_dir, i + 1, context->mutable_pixels(), o.width, o.height);
    stats.encode_s += seconds(b, Clock::now());
    ++stats.frames;
    if (progress) progress(i + 1, frames);
  }
  if (pipe) {
    const auto a = Clock::now();
    pipe->finish();
    stats.encode_s += seconds(a, Clock::now());
  }
  stats.scene_s = composer.scene_seconds();
  stats.overlay_s = composer.overlay_seconds();
  stats.total_s = seconds(t_start, Clock::now());
  return stats;
}

}  // namespace calmride::render
