pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

add_library(calmride_render src/camera.cpp src/offscreen_osmesa.cpp src/plot.cpp src/figures.cpp src/run_data.cpp src/scene.cpp src/video.cpp)
target_include_directories(calmride_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Cairo types appear in the plotting API; OSMesa stays behind OffscreenContext.
target_link_libraries(calmride_render PUBLIC calmride_output calmride_tracking calmride_drives calmride_planner PkgConfig::CAIRO Eigen3::Eigen
  PRIVATE PkgConfig::OSMESA calmride_warnings)
