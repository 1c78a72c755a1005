# What every module uses and none owns: input errors, strict JSON fields, CSV,
# interpolation and cubic splines, constants, exact discretisation.
add_library(calmride_core src/input_error.cpp src/input_file.cpp src/json_fields.cpp src/csv.cpp src/discretise.cpp src/cubic_spline.cpp)
target_include_directories(calmride_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calmride_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE calmride_warnings)
