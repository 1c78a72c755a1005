#pragma once
// Composed frames (3D scene plus overlay plots and a text panel) and the frame
// sinks: a PNG sequence and MP4 (H.264, yuv420p) through an ffmpeg pipe.
#include "calmride/render/offscreen.hpp"
#include "calmride/render/plot.hpp"
#include "calmride/render/run_data.hpp"
#include "calmride/render/scene.hpp"

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

namespace calmride::render {

// Draws frames of a run into an offscreen context: scene, then overlays.
class FrameComposer {
 public:
  FrameComposer(const RunData& run, OffscreenContext& context, CameraKind camera);
  ~FrameComposer();
  FrameComposer(const FrameComposer&) = delete;
  FrameComposer& operator=(const FrameComposer&) = delete;
  // Renders the frame at time t; `dt` since the previous frame drives the chase
  // camera's smoothing (0 resets it to the car's heading).
  void compose(double t, double dt);
  const Camera& camera() const { return camera_; }
  const std::vector<PanelFrame>& panels() const { return panels_; }  // overlay plot areas (device pixels)
  Rect overlay_band() const;                                         // the region the plots cover
  double scene_seconds() const { return scene_s_; }  // accumulated wall-clock in the 3D pass (incl. finish/read-back)
  double overlay_seconds() const { return overlay_s_; }  // accumulated in the Cairo overlay pass

 private:
  const RunData& run_;
  OffscreenContext& context_;
  CameraKind kind_;
  std::unique_ptr<SceneRenderer> scene_;
  Camera camera_;
  double smoothed_heading_ = 0.0;
  std::vector<unsigned char> band_pixels_;  // the plots without cursors, drawn once (ARGB32)
  int band_stride_ = 0;                     // bytes per row of band_pixels_
  std::vector<PanelFrame> panels_;
  double scene_s_ = 0.0, overlay_s_ = 0.0;
};

struct VideoOptions {
  int width = 1280, height = 720;
  double fps = 30.0;
  CameraKind camera = CameraKind::chase;
  std::optional<double> start, end;  // s; default: the whole run
  std::filesystem::path mp4;         // empty: no video
  std::filesystem::path frames_dir;  // empty: no PNG sequence
  GlBackend gl_backend = GlBackend::automatic;
  std::string source = "video options";  // names these options in messages
};

struct VideoStats {
  int frames = 0;
  GlBackend backend = GlBackend::automatic;  // the one that rendered (egl or osmesa)
  // Wall-clock: scene = 3D drawing and the backend's finish (OSMesa draws into
  // memory, EGL adds a read-back); encode = time spent handing frames to
  // ffmpeg, which encodes on the other core, and writing PNGs.
  double total_s = 0, scene_s = 0, overlay_s = 0, encode_s = 0;
};

// Checks before any rendering work: even positive size (yuv420p), fps > 0,
// a valid time range, writable outputs and an ffmpeg program when an MP4 is
// wanted. InputError otherwise.
void check_video_options(const VideoOptions& options, const RunData& run);

VideoStats render_video(const RunData& run, const VideoOptions& options,
                        const std::function<void(int done, int total)>& progress = {});

}  // namespace calmride::render
