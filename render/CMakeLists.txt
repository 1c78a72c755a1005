pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# Offscreen GL: EGL (Mesa's surfaceless platform) and/or OSMesa, at least one.
pkg_check_modules(EGL IMPORTED_TARGET egl)
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
if(NOT EGL_FOUND AND NOT OSMESA_FOUND)
  message(FATAL_ERROR "calmride_render needs EGL (libegl-dev) or OSMesa (libosmesa6-dev)")
endif()

set(offscreen_sources src/offscreen.cpp)
set(offscreen_libraries)
if(EGL_FOUND)
  list(APPEND offscreen_sources src/offscreen_egl.cpp)
  list(APPEND offscreen_libraries PkgConfig::EGL)
else()
  list(APPEND offscreen_sources src/offscreen_unavailable_egl.cpp)
endif()
if(OSMESA_FOUND)
  # libOSMesa also exports the gl* entry points; they dispatch through Mesa's
  # shared glapi, so they draw into whichever Mesa context (OSMesa or EGL) is current.
  list(APPEND offscreen_sources src/offscreen_osmesa.cpp)
  list(APPEND offscreen_libraries PkgConfig::OSMESA)
else()
  pkg_check_modules(OPENGL REQUIRED IMPORTED_TARGET opengl)
  list(APPEND offscreen_sources src/offscreen_unavailable_osmesa.cpp)
  list(APPEND offscreen_libraries PkgConfig::OPENGL)
endif()

add_library(calmride_render src/camera.cpp ${offscreen_sources} src/plot.cpp src/figures.cpp src/run_data.cpp src/scene.cpp src/video.cpp)
target_include_directories(calmride_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Cairo types appear in the plotting API; the GL backends stay behind OffscreenContext.
target_link_libraries(calmride_render PUBLIC calmride_output calmride_tracking calmride_drives calmride_planner PkgConfig::CAIRO Eigen3::Eigen
  PRIVATE ${offscreen_libraries} calmride_warnings)
