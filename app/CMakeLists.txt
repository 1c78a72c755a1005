# The run service, sweeps, reports and tuning: a library of their own so that
# tests (and the Python bindings) call exactly what the CLI calls.
add_library(calmride_app run_service.cpp loop_drive.cpp planner_process.cpp planner_protocol.cpp sweep.cpp report.cpp tune.cpp sickness.cpp)
target_include_directories(calmride_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(calmride_app PUBLIC nlohmann_json::nlohmann_json calmride_output calmride_render calmride_drives calmride_scenarios
  calmride_tracking PRIVATE calmride_planner_ipopt calmride_planner_solver calmride_warnings)

add_executable(calmride main.cpp)
target_compile_definitions(calmride PRIVATE CALMRIDE_VERSION="${PROJECT_VERSION}")
target_link_libraries(calmride PRIVATE calmride_app CLI11::CLI11 calmride_warnings)
set_target_properties(calmride PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
