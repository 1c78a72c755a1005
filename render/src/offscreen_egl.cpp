#include "internal/offscreen_backends.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace calmride::render::internal {
namespace {

std::string egl_error(const char* what) {
  char code[16];
  std::snprintf(code, sizeof code, "0x%04X", static_cast<unsigned>(eglGetError()));
  return std::string("EGL: ") + what + " (error " + code + ")";
}

// Mesa's surfaceless platform: no window system and no GPU needed (llvmpipe).
// Initialised once per process and never terminated: eglTerminate would pull
// the display from under every other live context.
EGLDisplay surfaceless_display() {
  static const EGLDisplay display = [] {
    const char* extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!extensions || !std::strstr(extensions, "EGL_MESA_platform_surfaceless"))
      throw std::runtime_error("EGL: the surfaceless platform (EGL_MESA_platform_surfaceless) is not available");
    const auto get_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_display) throw std::runtime_error("EGL: eglGetPlatformDisplayEXT is missing");
    EGLDisplay d = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor))
      throw std::runtime_error(egl_error("cannot initialise the surfaceless display"));
    return d;
  }();
  return display;
}

// Draws into a pbuffer; finish() reads it back bottom-up into top-row-first BGRA.
class EglContext final : public OffscreenContext {
 public:
  EglContext(int width, int height)
      : width_(width), height_(height), buffer_(static_cast<std::size_t>(width) * height * 4) {
    display_ = surfaceless_display();
    if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error(egl_error("desktop OpenGL is not available"));
    const EGLint config_attributes[] = {EGL_SURFACE_TYPE,
                                        EGL_PBUFFER_BIT,
                                        EGL_RENDERABLE_TYPE,
                                        EGL_OPENGL_BIT,
                                        EGL_RED_SIZE,
                                        8,
                                        EGL_GREEN_SIZE,
                                        8,
                                        EGL_BLUE_SIZE,
                                        8,
                                        EGL_ALPHA_SIZE,
                                        8,
                                        EGL_DEPTH_SIZE,
                                        24,
                                        EGL_SAMPLES,
                                        0,
                                        EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (!eglChooseConfig(display_, config_attributes, &config, 1, &count) || count < 1)
      throw std::runtime_error(egl_error("no RGBA8 + depth 24 pbuffer configuration"));
    const EGLint surface_attributes[] = {EGL_WIDTH, width, EGL_HEIGHT, height, EGL_NONE};
    surface_ = eglCreatePbufferSurface(display_, config, surface_attributes);
    if (surface_ == EGL_NO_SURFACE) throw std::runtime_error(egl_error("cannot create a pbuffer"));
    context_ =
        eglCreateContext(display_, config, EGL_NO_CONTEXT, nullptr);  // compatibility profile: the fixed pipeline
    if (context_ == EGL_NO_CONTEXT || !eglMakeCurrent(display_, surface_, surface_, context_)) {
      const std::string message = egl_error("cannot create and make current an OpenGL context");
      release();
      throw std::runtime_error(message);
    }
  }
  ~EglContext() override { release(); }
  GlBackend backend() const override { return GlBackend::egl; }
  int width() const override { return width_; }
  int height() const override { return height_; }
  void finish() override {
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, width_, height_, GL_BGRA, GL_UNSIGNED_BYTE, buffer_.data());
    const std::size_t stride = 4 * static_cast<std::size_t>(width_);
    row_.resize(stride);
    for (int top = 0, bottom = height_ - 1; top < bottom; ++top, --bottom) {
      std::uint8_t* a = buffer_.data() + stride * static_cast<std::size_t>(top);
      std::uint8_t* b = buffer_.data() + stride * static_cast<std::size_t>(bottom);
      std::memcpy(row_.data(), a, stride);
      std::memcpy(a, b, stride);
      std::memcpy(b, row_.data(), stride);
    }
  }
  const std::uint8_t* pixels() const override { return buffer_.data(); }
  std::uint8_t* mutable_pixels() override { return buffer_.data(); }

 private:
  void release() {
    if (eglGetCurrentContext() == context_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
    if (surface_ != EGL_NO_SURFACE) eglDestroySurface(display_, surface_);
  }
  int width_, height_;
  std::vector<std::uint8_t> buffer_, row_;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLSurface surface_ = EGL_NO_SURFACE;
  EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<OffscreenContext> create_egl_context(int width, int height) {
  return std::make_unique<EglContext>(width, height);
}

}  // namespace calmride::render::internal
