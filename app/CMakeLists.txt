# The sweep orchestration is a library of its own so that tests can use it.
add_library(calmride_sweep sweep.cpp report.cpp tune.cpp)
target_include_directories(calmride_sweep PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(calmride_sweep PUBLIC nlohmann_json::nlohmann_json calmride_scenarios calmride_tracking PRIVATE calmride_planner_ipopt calmride_render calmride_output calmride_warnings)

add_executable(calmride main.cpp)
target_compile_definitions(calmride PRIVATE CALMRIDE_VERSION="${PROJECT_VERSION}")
target_link_libraries(calmride PRIVATE calmride_scenarios calmride_output calmride_planner calmride_planner_ipopt
  calmride_vehicle calmride_tracking calmride_drives calmride_render calmride_sweep CLI11::CLI11 calmride_warnings)
set_target_properties(calmride PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
