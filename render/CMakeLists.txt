add_library(calmride_render src/camera.cpp)
target_include_directories(calmride_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calmride_render PUBLIC Eigen3::Eigen PRIVATE calmride_warnings)
