#pragma once
// A headless OpenGL context rendering into memory. Two backends stay behind
// this interface: EGL on Mesa's surfaceless platform (the successor) and OSMesa
// (removed from Mesa in 25.1; kept as the fallback while Debian ships it).
#include <cstdint>
#include <memory>
#include <string>

namespace calmride::render {

enum class GlBackend { automatic, egl, osmesa };
GlBackend parse_gl_backend(const std::string& name);  // "auto", "egl", "osmesa"; std::invalid_argument otherwise
std::string to_string(GlBackend backend);

class OffscreenContext {
 public:
  virtual ~OffscreenContext() = default;
  virtual GlBackend backend() const = 0;  // egl or osmesa
  virtual int width() const = 0;
  virtual int height() const = 0;
  // Waits for the GL and puts the frame into pixels(); call after drawing.
  virtual void finish() = 0;
  // Pixels after finish(): 4 bytes per pixel in B, G, R, A order, top row
  // first, stride 4 * width (Cairo's ARGB32 layout on little-endian machines).
  virtual const std::uint8_t* pixels() const = 0;
  virtual std::uint8_t* mutable_pixels() = 0;
};

// RGBA with a 24-bit depth buffer, made current on creation. `automatic` tries
// EGL first and falls back to OSMesa. Throws std::runtime_error if the asked
// backend (or, for automatic, neither) can be created.
std::unique_ptr<OffscreenContext> create_offscreen_context(int width, int height,
                                                           GlBackend backend = GlBackend::automatic);

}  // namespace calmride::render
