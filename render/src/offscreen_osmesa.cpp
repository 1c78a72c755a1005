#include "internal/offscreen_backends.hpp"

#include <GL/osmesa.h>

#include <stdexcept>
#include <vector>

namespace calmride::render::internal {
namespace {

// Renders straight into our buffer: finish() only waits for the GL.
class OsMesaContext final : public OffscreenContext {
 public:
  OsMesaContext(int width, int height)
      : width_(width), height_(height), buffer_(static_cast<std::size_t>(width) * height * 4) {
    context_ = OSMesaCreateContextExt(OSMESA_BGRA, 24, 0, 0, nullptr);
    if (!context_) throw std::runtime_error("OSMesa: cannot create an offscreen OpenGL context");
    if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width, height)) {
      OSMesaDestroyContext(context_);
      throw std::runtime_error("OSMesa: cannot make the context current");
    }
    OSMesaPixelStore(OSMESA_Y_UP, 0);  // row 0 is the top row
  }
  ~OsMesaContext() override { OSMesaDestroyContext(context_); }
  GlBackend backend() const override { return GlBackend::osmesa; }
  int width() const override { return width_; }
  int height() const override { return height_; }
  void finish() override { glFinish(); }
  const std::uint8_t* pixels() const override { return buffer_.data(); }
  std::uint8_t* mutable_pixels() override { return buffer_.data(); }

 private:
  int width_, height_;
  std::vector<std::uint8_t> buffer_;
  OSMesaContext context_ = nullptr;
};

}  // namespace

std::unique_ptr<OffscreenContext> create_osmesa_context(int width, int height) {
  return std::make_unique<OsMesaContext>(width, height);
}

}  // namespace calmride::render::internal
