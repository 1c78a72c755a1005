#pragma once
// The 3D scene: ground, the road built from the route (lane edges, roundabout
// islands), the planned and achieved paths on the road, and the vehicle body
// and wheels posed from the log. Drawn with OpenGL into the current context.
#include "calmride/render/camera.hpp"
#include "calmride/render/run_data.hpp"

#include <memory>
#include <string>

namespace calmride::render {

enum class CameraKind { chase, top, overview };
CameraKind parse_camera(const std::string& text, const std::string& source);  // InputError on anything else

// Cameras that follow the car; `smoothed_heading` is the chase camera's lagged heading.
Camera camera_for(CameraKind kind, const RunData& run, const VehiclePose& pose, double smoothed_heading, double aspect);

class SceneRenderer {
 public:
  explicit SceneRenderer(const RunData& run);  // needs a current GL context; `run` must outlive it
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;
  // The scene at time t (s): with the run's horizons, the plan followed then ahead of the car.
  void draw(const VehiclePose& pose, const Camera& camera, int width, int height, double t) const;

  // Colours, exposed for tests that look for them in the frame.
  static constexpr float body_colour[3] = {0.80f, 0.08f, 0.08f};
  static constexpr float horizon_colour[3] = {0.85f, 0.10f, 0.85f};      // the current plan's horizon
  static constexpr float moving_box_colour[3] = {0.10f, 0.35f, 0.85f};   // recorded road users
  static constexpr float static_box_colour[3] = {0.55f, 0.55f, 0.50f};   // static obstacles
  static constexpr float goal_colour[4] = {0.10f, 0.75f, 0.25f, 0.45f};  // a planning problem's goal region
  static constexpr float collision_colour[3] = {1.0f, 0.0f, 0.0f};       // the planned footprint once it collided

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace calmride::render
