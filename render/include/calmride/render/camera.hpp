#pragma once
// Pinhole camera: look-at view and perspective projection to pixel coordinates
// (origin top-left, x right, y down), as the offscreen renderer will use it.
#include <Eigen/Core>

#include <optional>

namespace calmride::render {

struct Camera {
  Eigen::Vector3d eye{0.0, 0.0, 10.0};    // m, world frame (z up)
  Eigen::Vector3d target{0.0, 0.0, 0.0};  // m
  Eigen::Vector3d up{0.0, 0.0, 1.0};
  double vertical_fov = 0.8;                    // rad
  double near_plane = 0.1, far_plane = 5000.0;  // m

  Eigen::Matrix4d view() const;
  Eigen::Matrix4d projection(double aspect) const;  // OpenGL clip-space convention
  // Pixel of a world point in a width x height image; empty if behind the camera.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world, int width, int height) const;
};

}  // namespace calmride::render
