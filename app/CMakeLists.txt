add_executable(calmride main.cpp)
target_compile_definitions(calmride PRIVATE CALMRIDE_VERSION="${PROJECT_VERSION}")
target_link_libraries(calmride PRIVATE calmride_scenarios calmride_output calmride_planner calmride_planner_ipopt
  calmride_vehicle calmride_tracking calmride_render CLI11::CLI11 calmride_warnings)
set_target_properties(calmride PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
