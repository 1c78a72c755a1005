// Rendering with real pixels: the car and the road where the camera math puts
// them, plotted curves through the expected pixels, the overlay clear of the
// car, MP4 output checked with ffprobe, identical frames for identical inputs.
#include "calmride/output/files.hpp"
#include "calmride/output/run_directory.hpp"
#include "calmride/planner/integral.hpp"
#include "calmride/render/figures.hpp"
#include "calmride/render/offscreen.hpp"
#include "calmride/render/plot.hpp"
#include "internal/draw.hpp"
#include "calmride/render/run_data.hpp"
#include "calmride/render/video.hpp"
#include "calmride/core/input_error.hpp"

#include "test_support.hpp"

#include "program.hpp"
#include "scratch.hpp"

#include <gtest/gtest.h>

#include <optional>

#include <fstream>
#include <limits>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

using namespace calmride;
using namespace calmride::render;
namespace fs = std::filesystem;

namespace {
// The encoder's temporary (.NAME.partial.XXXXXX.mp4) is still in `dir`.
bool has_partial_file(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename().string().find(".partial.") != std::string::npos) return true;
  return false;
}

// A constant-speed plan along the centre of a built-in route, written as a run directory.
fs::path write_run(const std::string& scenario, double speed, const std::string& name) {
  const scenarios::Route route(scenarios::load_scenario(scenario));
  planner::Plan plan = test::centre_plan(route, [speed](double) { return speed; });
  plan.scenario_source = scenario;
  const fs::path dir = test::scratch_dir(name) / "run";
  output::RunDirectory(dir).write_plan(plan);
  return dir;
}

struct Pixel {
  int r, g, b;
};
Pixel pixel(const OffscreenContext& c, double x, double y) {
  const int px = static_cast<int>(x), py = static_cast<int>(y);
  const std::uint8_t* p = c.pixels() + 4 * (static_cast<std::size_t>(py) * c.width() + px);
  return {p[2], p[1], p[0]};  // stored B, G, R, A
}

// Every scene test runs on both offscreen backends.
class RenderOn : public ::testing::TestWithParam<GlBackend> {};
std::string backend_name(const ::testing::TestParamInfo<GlBackend>& info) { return to_string(info.param); }

// A program's output, run without a shell.
std::string run_command(const std::string& command) { return test::run_program(test::split_words(command)).out; }

}  // namespace

INSTANTIATE_TEST_SUITE_P(Backends, RenderOn, ::testing::Values(GlBackend::egl, GlBackend::osmesa), backend_name);

// Both backends run Mesa's llvmpipe: the same scene gives the same bytes, on every camera.
TEST(Render, EglAndOsMesaDrawIdenticalPixels) {
  const RunData run = load_run(write_run("roundabout", 9.0, "backends"));
  for (CameraKind camera : {CameraKind::chase, CameraKind::top, CameraKind::overview}) {
    std::vector<std::vector<std::uint8_t>> frames;
    for (GlBackend backend : {GlBackend::egl, GlBackend::osmesa}) {
      auto context = create_offscreen_context(480, 270, backend);
      ASSERT_EQ(context->backend(), backend);
      FrameComposer composer(run, *context, camera);
      composer.compose(0.0, 0.0);
      composer.compose(6.0, 6.0);
      frames.emplace_back(context->pixels(), context->pixels() + 480 * 270 * 4);
    }
    std::size_t differing = 0;
    for (std::size_t i = 0; i < frames[0].size(); ++i) differing += frames[0][i] != frames[1][i];
    EXPECT_EQ(differing, 0u) << "camera " << static_cast<int>(camera);
  }
  EXPECT_EQ(create_offscreen_context(16, 16)->backend(), GlBackend::egl);  // automatic: EGL first
  EXPECT_EQ(parse_gl_backend("osmesa"), GlBackend::osmesa);
  EXPECT_THROW(parse_gl_backend("vulkan"), std::invalid_argument);
}

TEST_P(RenderOn, CarAndRoadAppearWhereTheCameraMathPutsThem) {
  const RunData run = load_run(write_run("s-bend", 10.0, "scene"));
  auto context = create_offscreen_context(640, 480, GetParam());
  FrameComposer composer(run, *context, CameraKind::top);
  const double t = 2.0;  // on the first straight, heading east
  composer.compose(t, 0.0);
  const VehiclePose pose = run.pose_at(t);
  const Camera& cam = composer.camera();
  // The bonnet (ahead of the glasshouse), its colour red dominant.
  const auto car = cam.project(pose.position + Eigen::Vector3d(1.5, 0.0, 0.57), 640, 480);
  ASSERT_TRUE(car.has_value());
  const Pixel body = pixel(*context, car->x(), car->y());
  EXPECT_GT(body.r, 120);
  EXPECT_GT(body.r, 2 * body.g);
  EXPECT_GT(body.r, 2 * body.b);
  // Asphalt 1 m right of the lane centre, 8 m behind the car: grey.
  const auto road = cam.project(Eigen::Vector3d(pose.position.x() - 8.0, pose.position.y() - 1.0, 0.0), 640, 480);
  ASSERT_TRUE(road.has_value());
  const Pixel asphalt = pixel(*context, road->x(), road->y());
  EXPECT_LT(std::abs(asphalt.r - asphalt.g), 12);
  EXPECT_LT(std::abs(asphalt.g - asphalt.b), 12);
  EXPECT_LT(asphalt.r, 110);
  // Grass 12 m to the side: green dominant.
  const auto side = cam.project(Eigen::Vector3d(pose.position.x(), pose.position.y() + 12.0, 0.0), 640, 480);
  ASSERT_TRUE(side.has_value());
  const Pixel grass = pixel(*context, side->x(), side->y());
  EXPECT_GT(grass.g, grass.r + 15);
  EXPECT_GT(grass.g, grass.b + 15);
}

TEST_P(RenderOn, IdenticalInputsGiveIdenticalFrames) {
  const RunData run = load_run(write_run("roundabout", 9.0, "determinism"));
  std::vector<std::uint8_t> first;
  for (int i = 0; i < 2; ++i) {
    auto context = create_offscreen_context(320, 240, GetParam());
    FrameComposer composer(run, *context, CameraKind::chase);
    composer.compose(0.0, 0.0);
    composer.compose(3.0, 3.0);
    const std::vector<std::uint8_t> frame(context->pixels(), context->pixels() + 320 * 240 * 4);
    if (i == 0)
      first = frame;
    else
      EXPECT_TRUE(frame == first);
  }
}

// Front and back differ from above: head lamps light at the nose, tail lamps dark at the back.
TEST_P(RenderOn, TheCarsFrontAndBackDifferInTopView) {
  const RunData run = load_run(write_run("s-bend", 10.0, "lamps"));
  auto context = create_offscreen_context(640, 480, GetParam());
  FrameComposer composer(run, *context, CameraKind::top);
  composer.compose(2.0, 0.0);  // heading east on the first straight
  const VehiclePose pose = run.pose_at(2.0);
  const vehicle::VehicleParams& car = run.vehicle;
  const double centre = 0.5 * (car.cog_to_front - car.cog_to_rear()), y = 0.5 * car.body_width - 0.28;
  auto at = [&](double along) {
    const auto p = composer.camera().project(pose.position + Eigen::Vector3d(along, y, 0.58), 640, 480);
    return pixel(*context, p->x(), p->y());
  };
  const Pixel head = at(centre + 0.5 * car.body_length - 0.06), tail = at(centre - 0.5 * car.body_length + 0.05);
  EXPECT_GT(head.g, 180) << head.r << " " << head.g << " " << head.b;  // pale yellow
  EXPECT_GT(head.b, 120);
  EXPECT_LT(tail.r, 110) << tail.r << " " << tail.g << " " << tail.b;  // dark red, darker than the red body
  EXPECT_LT(tail.g, 30);
  // The speed panel is in km/h, as the text panel: 10 m/s plots at 36.
  const PanelFrame& speed = composer.panels().at(2);
  EXPECT_LT(speed.y_min, 36.0);
  EXPECT_GT(speed.y_max, 36.0);
  EXPECT_GT(speed.y_min, 30.0);
}

TEST_P(RenderOn, DefaultOverlayLeavesTheCarVisible) {
  const RunData run = load_run(write_run("a12-exit", 12.0, "overlay"));
  auto context = create_offscreen_context(1280, 720, GetParam());
  FrameComposer composer(run, *context, CameraKind::chase);
  for (double t : {5.0, 20.0, 40.0}) {
    composer.compose(t, 0.0);
    const VehiclePose pose = run.pose_at(t);
    const Eigen::Vector3d fwd(std::cos(pose.heading), std::sin(pose.heading), 0.0), left(-fwd.y(), fwd.x(), 0.0);
    const Eigen::Vector3d ground(pose.position.x(), pose.position.y(), 0.0);
    for (double along : {-2.4, 2.1})
      for (double side : {-0.95, 0.95}) {  // the footprint's corners on the road
        const auto p = composer.camera().project(ground + along * fwd + side * left, 1280, 720);
        ASSERT_TRUE(p.has_value());
        EXPECT_LT(p->y(), composer.overlay_band().y) << "t = " << t;
        EXPECT_GT(p->x(), 0.0);
        EXPECT_LT(p->x(), 1280.0);
        EXPECT_FALSE(p->x() < 0.42 * 1280 && p->y() < 0.16 * 720) << "under the text panel at t = " << t;
      }
  }
}

// A map keeps one scale on both axes; a log axis puts decades equally far apart.
TEST(Plot, EqualAspectAndLogAxesMapAsDefined) {
  const internal::Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 600, 300));
  const internal::Context painter(cairo_create(surface.get()));
  Panel map{"map", "x", "y", {}, false};
  map.equal_aspect = true;
  map.series.push_back({"circle", {}, {}, {0, 0, 0, 1}, 1.0, false});
  for (int i = 0; i <= 64; ++i)
    map.series[0].x.push_back(50.0 * std::cos(i * 0.1)), map.series[0].y.push_back(20.0 + 50.0 * std::sin(i * 0.1));
  const PanelFrame f = internal::draw_panel(painter.get(), map, {0, 0, 600, 300}, 10.0);
  EXPECT_NEAR((f.x_max - f.x_min) / f.area.w, (f.y_max - f.y_min) / f.area.h, 1e-12);
  EXPECT_NEAR(f.to_x(50.0) - f.to_x(0.0), f.to_y(20.0) - f.to_y(70.0), 1e-9);  // the radius, 50 m, as long both ways
  Panel log{"log", "x", "y", {}, false};
  log.log_y = true;
  log.series.push_back({"decades", {0.0, 1.0, 2.0, 3.0}, {1.0, 10.0, 100.0, -5.0}, {0, 0, 0, 1}, 1.0, false});
  const PanelFrame g = internal::draw_panel(painter.get(), log, {0, 0, 600, 300}, 10.0);
  EXPECT_NEAR(g.to_y(1.0) - g.to_y(10.0), g.to_y(10.0) - g.to_y(100.0), 1e-9);
  EXPECT_GT(g.to_y(1.0), g.to_y(10.0));          // up the page
  EXPECT_NEAR(g.y_max, 2.0 + 0.05 * 2.0, 1e-9);  // the non-positive point is left out of the range
}

// A panel too short to make room in its corners gives the legend rows of its own above the plot area.
TEST(Plot, ALegendThatWouldCoverDataInAShortPanelGetsRowsAboveIt) {
  const internal::Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 600, 100));
  const internal::Context painter(cairo_create(surface.get()));
  Panel crowded{std::string(60, 'W'), "x", "y", {}, true};
  for (int i = 0; i < 5; ++i) {  // level lines, densely sampled, through every corner
    Series line{"series number " + std::to_string(i), {}, {}, {0, 0, 1, 1}, 1.0, false};
    for (int k = 0; k <= 100; ++k) line.x.push_back(0.01 * k), line.y.push_back(double(i));
    crowded.series.push_back(line);
  }
  const double font = 8.0;
  const PanelFrame f = internal::draw_panel(painter.get(), crowded, {0, 0, 600, 100}, font);
  const double rows = (f.area.y - 1.8 * font) / (1.1 * font);
  EXPECT_GE(rows, 0.99);  // at least one row above the plot
  EXPECT_NEAR(rows, std::round(rows), 1e-9);
  EXPECT_NEAR(f.y_max - f.y_min, 4.0 * 1.1, 1e-9);  // the range was not stretched instead
}

TEST(Plot, AKnownCurvePassesThroughTheExpectedPixels) {
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 600, 400);
  cairo_t* cr = cairo_create(s);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  Panel panel{"line", "x", "y", {}, false};
  Series line{"y = 2x", {0.0, 10.0}, {0.0, 20.0}, {0.0, 0.0, 1.0, 1.0}, 3.0, false};
  panel.series.push_back(line);
  const PanelFrame f = internal::draw_panel(cr, panel, {0, 0, 600, 400}, 12.0);
  cairo_destroy(cr);
  cairo_surface_flush(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  const int stride = cairo_image_surface_get_stride(s);
  for (double x : {2.0, 5.0, 8.0}) {
    const int px = static_cast<int>(std::lround(f.to_x(x))), py = static_cast<int>(std::lround(f.to_y(2.0 * x)));
    const unsigned char* p = data + py * stride + 4 * px;
    EXPECT_GT(p[0], 200) << x;  // blue
    EXPECT_LT(p[2], 60) << x;   // little red
  }
  // Off the curve: white background.
  const unsigned char* q = data + static_cast<int>(f.to_y(15.0)) * stride + 4 * static_cast<int>(f.to_x(2.0));
  EXPECT_GT(q[2], 200);
  EXPECT_NEAR(f.to_x(0.0), f.area.x, 1e-9);  // axes span the data
  cairo_surface_destroy(s);
}

// Legends never cover data: one row in the title band when it fits; otherwise
// the corner box with no data points in it when there is one. A non-finite point
// breaks a line (one series for +-limits) without widening the ranges.
TEST(Plot, LegendsGoWhereTheyCoverNoData) {
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 600, 300);
  cairo_t* cr = cairo_create(s);
  std::vector<double> x, y;
  for (int i = 0; i <= 200; ++i)
    x.push_back(0.05 * i), y.push_back(i < 100 ? 0.0 : 1.0);  // low on the left, high on the right
  const Series data{"data", x, y, {0, 0, 1, 1}, 1.0, false}, other{"a second series", x, y, {1, 0, 0, 1}, 1.0, true};
  auto expect_uncovered = [&x](const PanelFrame& frame, const Rect& box, const std::vector<double>& ys) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double px = frame.to_x(x[i]), py = frame.to_y(ys[i]);
      EXPECT_FALSE(px >= box.x && px <= box.x + box.w && py >= box.y && py <= box.y + box.h) << i;
    }
  };
  const Panel short_title{"t", "x", "y", {data, other}, true};
  const PanelFrame f = internal::draw_panel(cr, short_title, {0, 0, 600, 300}, 12.0);
  EXPECT_FALSE(internal::legend_box(cr, short_title, f, 12.0).has_value());  // in the title band
  const Panel long_title{std::string(80, 'W'), "x", "y", {data, other}, true};
  const PanelFrame g = internal::draw_panel(cr, long_title, {0, 0, 600, 300}, 12.0);
  const std::optional<Rect> box = internal::legend_box(cr, long_title, g, 12.0);
  ASSERT_TRUE(box.has_value());
  expect_uncovered(g, *box, y);
  EXPECT_LT(box->x, g.area.x + g.area.w / 2.0);  // top left: the data hold the top right (the first choice)
  EXPECT_LT(box->y, g.area.y + g.area.h / 2.0);
  // Data everywhere along the top and bottom (a square wave): the range grows so that the box covers none.
  std::vector<double> wave;
  for (int i = 0; i <= 200; ++i) wave.push_back(i % 20 < 10 ? 1.0 : -1.0);
  const Panel crowded{std::string(80, 'W'), "x", "y", {Series{"wave", x, wave, {0, 0, 1, 1}, 1.0, false}, other}, true};
  const PanelFrame c = internal::draw_panel(cr, crowded, {0, 0, 600, 300}, 12.0);
  const std::optional<Rect> free = internal::legend_box(cr, crowded, c, 12.0);
  ASSERT_TRUE(free.has_value());
  expect_uncovered(c, *free, wave);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Panel limits{"limits",
                     "x",
                     "y",
                     {Series{"+-1", {0.0, 1.0, nan, 0.0, 1.0}, {1.0, 1.0, nan, -1.0, -1.0}, {0, 0, 0, 1}, 1.0, true}},
                     false};
  const PanelFrame h = internal::draw_panel(cr, limits, {0, 0, 600, 300}, 12.0);
  EXPECT_LE(h.y_min, -1.0);
  EXPECT_GE(h.y_max, 1.0);
  EXPECT_LT(h.y_max, 2.0);
  cairo_destroy(cr);
  cairo_surface_destroy(s);
}

// Absurd data draws in bounded time: values far beyond their own spread's
// precision, infinities and NaNs (plot hung on an offset of 1e18 before).
TEST(Plot, AbsurdValuesDrawInBoundedTime) {
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 300, 200);
  cairo_t* cr = cairo_create(s);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::vector<double>> ys = {
      {1e18, 1e18 + 1.0, 1e18}, {-1e300, 1e300, 0.0}, {nan, inf, 1.0}, {5.0, 5.0, 5.0}};
  for (const std::vector<double>& y : ys) {
    Panel panel{"absurd", "t", "y", {Series{"y", {0.0, 1.0, 2.0}, y, {0, 0, 1, 1}, 1.0, false}}, true};
    const PanelFrame f = internal::draw_panel(cr, panel, {0, 0, 300, 200}, 10.0);
    EXPECT_TRUE(std::isfinite(f.y_min) && std::isfinite(f.y_max) && f.y_max > f.y_min);
  }
  cairo_destroy(cr);
  cairo_surface_destroy(s);
}

TEST(Video, Mp4HasTheFramesSizeAndCodecAsked) {
  const RunData run = load_run(write_run("s-bend", 12.0, "video"));
  VideoOptions o;
  o.width = 320, o.height = 240, o.fps = 10.0, o.start = 1.0, o.end = 2.9;
  o.mp4 = test::scratch_dir("video") / "clip.mp4";
  o.frames_dir = test::scratch_dir("video") / "frames";
  const VideoStats stats = render_video(run, o);
  EXPECT_EQ(stats.frames, 20);  // t = 1.0, 1.1, ..., 2.9
  const std::string probe = run_command(
      "ffprobe -v error -select_streams v:0 -count_frames -show_entries "
      "stream=codec_name,width,height,pix_fmt,nb_read_frames -of csv=p=0 " +
      o.mp4.string());
  EXPECT_EQ(probe, "h264,320,240,yuv420p,20\n");
  EXPECT_TRUE(fs::exists(o.frames_dir / "frame_000020.png"));
  EXPECT_FALSE(has_partial_file(o.mp4.parent_path()));
}

TEST(Video, BadOptionsAreRejectedBeforeRendering) {
  const RunData run = load_run(write_run("s-bend", 12.0, "badvideo"));
  VideoOptions o;
  o.mp4 = test::scratch_dir("bad") / "x.mp4";
  o.width = 641;
  EXPECT_THROW(check_video_options(o, run), InputError);  // odd width for yuv420p
  o.width = 640;
  o.start = 100.0;
  EXPECT_THROW(check_video_options(o, run), InputError);  // past the run's end
  o.start.reset();
  o.mp4 = "/proc/calmride/x.mp4";
  EXPECT_THROW(check_video_options(o, run), InputError);  // unwritable
  o.mp4 = test::scratch_dir("bad") / "x.avi";
  EXPECT_THROW(check_video_options(o, run), InputError);
  o.mp4 = test::scratch_dir("bad") / "dir.mp4";
  fs::create_directories(o.mp4);
  EXPECT_THROW(check_video_options(o, run), InputError);  // a directory where the video goes
  o.mp4 = test::scratch_dir("bad") / (std::string(248, 'v') + ".mp4");
  EXPECT_THROW(check_video_options(o, run), InputError);  // its temporary name would exceed 255 characters
  o.mp4 = test::scratch_dir("bad") / "x.mp4";
  const std::string path = std::getenv("PATH");
  ::setenv("PATH", "/nonexistent", 1);
  try {
    check_video_options(o, run);
    ADD_FAILURE() << "missing ffmpeg not detected";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ffmpeg"), std::string::npos);
  }
  ::setenv("PATH", path.c_str(), 1);
  EXPECT_NO_THROW(check_video_options(o, run));
}

namespace {

// Renders a short clip with a fake `ffmpeg` (a shell script with `body`) first on
// PATH; returns the error it raised ("" if none) and where the video would go.
std::pair<std::string, fs::path> render_with_fake_ffmpeg(const std::string& tag, const std::string& body) {
  const RunData run = load_run(write_run("s-bend", 12.0, tag));
  const fs::path bin = test::scratch_dir(tag + "_bin");
  {
    std::ofstream script(bin / "ffmpeg");
    script << "#!/bin/sh\n" << body << "\n";
  }
  fs::permissions(bin / "ffmpeg", fs::perms::owner_all);
  VideoOptions o;
  o.width = 64, o.height = 48, o.fps = 5.0, o.start = 0.0, o.end = 5.0;
  o.mp4 = test::scratch_dir(tag + "_out") / "clip.mp4";
  const std::string path = std::getenv("PATH");
  ::setenv("PATH", (bin.string() + ":" + path).c_str(), 1);
  std::string error;
  try {
    render_video(run, o);
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  ::setenv("PATH", path.c_str(), 1);
  return {error, o.mp4};
}

}  // namespace

TEST(Video, AnEncoderThatDiesLeavesNoPartialFileAndAClearError) {
  const auto [error, mp4] = render_with_fake_ffmpeg("deadvideo", "exit 3");  // exits without reading a frame
  EXPECT_NE(error.find("ffmpeg"), std::string::npos) << "a dead encoder was not reported: " << error;
  EXPECT_FALSE(fs::exists(mp4));
  EXPECT_FALSE(has_partial_file(mp4.parent_path()));
}

// Output names reach ffmpeg as one argument, never through a shell: a `$(...)`,
// quotes, spaces or a colon are just part of the file name.
TEST(Video, HostileOutputNamesAreNotInterpreted) {
  const RunData run = load_run(write_run("s-bend", 12.0, "hostile"));
  const fs::path dir = test::scratch_dir("hostile_out");
  VideoOptions o;
  o.width = 64, o.height = 48, o.fps = 5.0, o.start = 0.0, o.end = 0.4;
  o.mp4 = dir / "v$(touch INJECTED) \"q\" 'a:b'.mp4";
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);  // a relative `touch` would land here
  render_video(run, o);
  fs::current_path(cwd);
  EXPECT_TRUE(fs::exists(o.mp4));
  EXPECT_FALSE(fs::exists(dir / "INJECTED"));
  EXPECT_FALSE(fs::exists(cwd / "INJECTED"));
}

// A dead encoder's own message reaches the error.
TEST(Video, TheEncodersMessageIsReported) {
  const auto [error, mp4] = render_with_fake_ffmpeg("encoder_message", "echo 'Unknown encoder libx264' >&2\nexit 1");
  EXPECT_NE(error.find("Unknown encoder libx264"), std::string::npos) << error;
  EXPECT_FALSE(has_partial_file(mp4.parent_path()));
}

TEST(Figures, PngSvgAndPdfAreWrittenWhole) {
  const RunData a = load_run(write_run("roundabout", 9.0, "fig_a"));
  const RunData b = load_run(write_run("roundabout", 11.0, "fig_b"));
  const fs::path dir = test::scratch_dir("figures");
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* ext : {".png", ".svg", ".pdf"}) {
    write_figure({a, b}, dir / (std::string("compare") + ext));
    EXPECT_GT(fs::file_size(dir / (std::string("compare") + ext)), 10000u) << ext;
  }
  cairo_surface_t* png = cairo_image_surface_create_from_png((dir / "compare.png").c_str());
  EXPECT_EQ(cairo_image_surface_get_width(png), 1652);
  cairo_surface_destroy(png);
  EXPECT_THROW(write_figure({a}, dir / "figure.bmp"), InputError);
  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos);
}

// The renderer draws the car that was driven (vehicle.json), not a fixed one:
// a 6 m long body reaches a point 2.6 m ahead of the CoG, the default 4.5 m one does not.
TEST_P(RenderOn, DrawsTheVehicleOfTheRunDirectory) {
  auto bonnet_is_red = [](const RunData& run) {
    auto context = create_offscreen_context(640, 480, GetParam());
    FrameComposer composer(run, *context, CameraKind::top);
    composer.compose(2.0, 0.0);
    const auto at = composer.camera().project(run.pose_at(2.0).position + Eigen::Vector3d(2.6, 0.0, 0.57), 640, 480);
    const Pixel p = pixel(*context, at->x(), at->y());
    return p.r > 120 && p.r > 2 * p.g;
  };
  const fs::path dir = write_run("s-bend", 10.0, "vehicle");
  EXPECT_FALSE(bonnet_is_red(load_run(dir)));
  vehicle::VehicleParams long_car;
  long_car.body_length = 6.0;
  output::write_json_atomic(output::RunDirectory(dir).vehicle_json(), vehicle::to_json(long_car));
  const RunData run = load_run(dir);
  EXPECT_EQ(run.vehicle.body_length, 6.0);
  EXPECT_TRUE(bonnet_is_red(run));
}

// A drive's kept plans: the one followed at the frame's time is drawn ahead of
// the car in the horizon colour; an earlier plan is not.
TEST_P(RenderOn, TheCurrentPlansHorizonIsDrawnAheadOfTheCar) {
  const fs::path dir = write_run("s-bend", 10.0, "horizon");
  const output::RunDirectory files(dir);
  planner::Plan first = files.read_plan(), second = first;
  second.rows.erase(second.rows.begin(), second.rows.begin() + 8);  // from t = 1.6 s (2 m rows at 10 m/s)
  for (planner::PlanRow& r : second.rows) r.y += 1.0;  // 1 m to the left on the first straight (heading east)
  files.write_plans({first, second});
  const RunData run = load_run(dir);
  ASSERT_EQ(run.horizons.size(), 2u);
  auto context = create_offscreen_context(640, 480, GetParam());
  FrameComposer composer(run, *context, CameraKind::top);
  const auto colour_ahead = [&](double t) {
    composer.compose(t, 0.0);
    const VehiclePose pose = run.pose_at(t);
    const auto p = composer.camera().project(Eigen::Vector3d(pose.position.x() + 10.0, 1.0, 0.05), 640, 480);
    EXPECT_TRUE(p.has_value());
    return pixel(*context, p->x(), p->y());
  };
  const Pixel now = colour_ahead(2.0), before = colour_ahead(1.0);
  EXPECT_GT(now.r, 150);
  EXPECT_GT(now.b, 150);
  EXPECT_LT(now.g, 80);
  EXPECT_FALSE(before.r > 150 && before.b > 150 && before.g < 80);  // the first plan runs along the centre
}

// CommonRoad's recorded road users: a box where the obstacle is at the frame's time
// (dynamic obstacle 501 of the example drives at 10 m/s from x = 5 m until t = 5 s),
// none after its last state; the static one always.
TEST_P(RenderOn, RecordedRoadUsersAreDrawnWhereTheyAreAtTheFrameTime) {
  const fs::path dir =
      write_run(std::string(CALMRIDE_SOURCE_DIR) + "/examples/commonroad/ZAM_Calmride-1_1_T-1.xml", 10.0, "boxes");
  const RunData run = load_run(dir);
  ASSERT_EQ(run.route->scenario().boxes_drawn.size(), 2u);
  auto context = create_offscreen_context(640, 480, GetParam());
  FrameComposer composer(run, *context, CameraKind::top);
  const auto colour_at = [&](double t, double x, double y) {
    composer.compose(t, 0.0);
    const auto p = composer.camera().project(Eigen::Vector3d(x, y, 1.5), 640, 480);
    EXPECT_TRUE(p.has_value());
    return pixel(*context, p->x(), p->y());
  };
  const auto moving = [](const Pixel& p) { return p.b > 150 && p.b > 2 * p.r; };
  EXPECT_TRUE(moving(colour_at(2.0, 25.0, 3.5)));  // 5 m + 2 s x 10 m/s
  EXPECT_FALSE(moving(colour_at(2.0, 35.0, 3.5)));
  EXPECT_FALSE(moving(colour_at(5.5, 55.0, 3.5)));  // its record ended at t = 5 s
  const Pixel parked = colour_at(3.0, 45.0, 3.5);
  EXPECT_NEAR(parked.r, parked.g, 25);
  EXPECT_GT(parked.r, 90);
}

// A trajectory judged in a world: its lanelets, road users and goal come from the world the plan
// records; the planned footprint (feasibility.json) is outlined white, red from the first collision on.
TEST_P(RenderOn, AJudgedTrajectoryShowsItsWorldAndItsFootprintTurnsRedOnCollision) {
  const std::string example = std::string(CALMRIDE_SOURCE_DIR) + "/examples/commonroad/ZAM_Calmride-1_1_T-1.xml";
  const fs::path dir = write_run(example, 10.0, "world");
  planner::Plan plan = output::RunDirectory(dir).read_plan();
  plan.world_source = example + "#problem=1";
  plan.world_t0 = 0.5;  // the plan's t = 0 is the world's 0.5 s
  output::RunDirectory(dir).write_plan(plan);
  std::ofstream(dir / "feasibility.json")
      << R"({"road_users": {"count": 2, "planned": {"collision": {"id": "500", "t": 3.5},)"
      << R"( "footprint_m": {"length": 4.5, "width": 1.8, "centre_ahead": 1.0}}, "achieved": null}})";
  const RunData run = load_run(dir);
  ASSERT_TRUE(run.world);
  EXPECT_EQ(run.world->lanes.size(), 4u);
  ASSERT_EQ(run.world->users.size(), 2u);
  EXPECT_NEAR(run.world->users[1].states.front().t, -0.5, 1e-12);  // world times shifted to the plan's
  ASSERT_EQ(run.world->goal.size(), 1u);
  EXPECT_EQ(run.world->goal.front().size(), 4u);  // the goal rectangle
  EXPECT_NEAR(*run.world->first_collision, 3.0, 1e-12);
  auto context = create_offscreen_context(640, 480, GetParam());
  FrameComposer composer(run, *context, CameraKind::top);
  const auto front_edge = [&](double t) {  // the footprint's front edge, 1 + 2.25 m ahead of the planned pose
    composer.compose(t, 0.0);
    const VehiclePose p = run.planned_at(t);
    const Eigen::Vector3d at = p.position + 3.25 * Eigen::Vector3d(std::cos(p.heading), std::sin(p.heading), 0.0);
    const auto px = composer.camera().project(at, 640, 480);
    EXPECT_TRUE(px.has_value());
    return pixel(*context, px->x(), px->y());
  };
  const Pixel before = front_edge(2.0), after = front_edge(4.0);
  EXPECT_GT(before.r, 220);
  EXPECT_GT(before.g, 220);
  EXPECT_GT(before.b, 220);
  EXPECT_GT(after.r, 220);
  EXPECT_LT(after.g, 40);
  EXPECT_LT(after.b, 40);
}
