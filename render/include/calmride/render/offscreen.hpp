#pragma once
// A headless OpenGL context rendering into memory. The backend (OSMesa here;
// EGL surfaceless would be the successor, Mesa removed OSMesa in 25.1) stays
// behind this interface.
#include <cstdint>
#include <memory>

namespace calmride::render {

class OffscreenContext {
 public:
  virtual ~OffscreenContext() = default;
  virtual int width() const = 0;
  virtual int height() const = 0;
  // Pixels after glFinish: 4 bytes per pixel in B, G, R, A order, top row
  // first, stride 4 * width (Cairo's ARGB32 layout on little-endian machines).
  virtual const std::uint8_t* pixels() const = 0;
  virtual std::uint8_t* mutable_pixels() = 0;
};

// OSMesa (llvmpipe), RGBA with a 24-bit depth buffer, made current on creation.
// Throws std::runtime_error if the context cannot be created.
std::unique_ptr<OffscreenContext> create_offscreen_context(int width, int height);

}  // namespace calmride::render
