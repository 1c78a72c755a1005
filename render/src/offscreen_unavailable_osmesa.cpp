// Built when the OSMesa development files were missing at configure time.
#include "internal/offscreen_backends.hpp"

#include <stdexcept>

namespace calmride::render::internal {

std::unique_ptr<OffscreenContext> create_osmesa_context(int, int) {
  throw std::runtime_error("OSMesa: this calmride was built without it");
}

}  // namespace calmride::render::internal
