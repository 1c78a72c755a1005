#pragma once
// The backends behind create_offscreen_context; each throws std::runtime_error
// when it is not available (not built in, no driver, no display).
#include "calmride/render/offscreen.hpp"

namespace calmride::render::internal {

std::unique_ptr<OffscreenContext> create_egl_context(int width, int height);
std::unique_ptr<OffscreenContext> create_osmesa_context(int width, int height);

}  // namespace calmride::render::internal
