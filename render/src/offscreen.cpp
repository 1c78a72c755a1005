#include "calmride/render/offscreen.hpp"

#include "internal/offscreen_backends.hpp"

#include <stdexcept>

namespace calmride::render {

GlBackend parse_gl_backend(const std::string& name) {
  if (name == "auto") return GlBackend::automatic;
  if (name == "egl") return GlBackend::egl;
  if (name == "osmesa") return GlBackend::osmesa;
  throw std::invalid_argument("unknown GL backend \"" + name + "\" (expected auto, egl or osmesa)");
}

std::string to_string(GlBackend backend) {
  switch (backend) {
    case GlBackend::egl:
      return "egl";
    case GlBackend::osmesa:
      return "osmesa";
    case GlBackend::automatic:
      break;
  }
  return "auto";
}

std::unique_ptr<OffscreenContext> create_offscreen_context(int width, int height, GlBackend backend) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("offscreen context needs a positive size");
  switch (backend) {
    case GlBackend::egl:
      return internal::create_egl_context(width, height);
    case GlBackend::osmesa:
      return internal::create_osmesa_context(width, height);
    case GlBackend::automatic:
      break;
  }
  try {
    return internal::create_egl_context(width, height);
  } catch (const std::runtime_error& egl_error) {
    try {
      return internal::create_osmesa_context(width, height);
    } catch (const std::runtime_error& osmesa_error) {
      throw std::runtime_error(std::string(egl_error.what()) + "; " + osmesa_error.what());
    }
  }
}

}  // namespace calmride::render
