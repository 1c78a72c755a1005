file(GLOB scenario_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/*.json ${CMAKE_CURRENT_SOURCE_DIR}/data/*.xodr)
list(JOIN scenario_files "|" scenario_list)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenario_texts.cpp)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded} "-DFILES=${scenario_list}" -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_scenarios.cmake
  DEPENDS ${scenario_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_scenarios.cmake
  COMMENT "Embedding built-in scenarios"
  VERBATIM)

add_library(calmride_scenarios
  src/scenario.cpp
  src/builtin.cpp
  src/route.cpp
  src/polyline.cpp
  src/clothoid.cpp
  src/surface.cpp
  src/opendrive_reader.cpp
  src/commonroad_reader.cpp
  src/commonroad_route.cpp
  src/centre_smoothing.cpp
  src/opendrive_geometry.cpp
  src/opendrive_route.cpp
  src/lane_transition.cpp
  src/points_lane.cpp
  src/shapes.cpp
  src/world.cpp
  src/world_check.cpp
  ${embedded})
target_include_directories(calmride_scenarios PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calmride_scenarios PUBLIC calmride_core Eigen3::Eigen PRIVATE pugixml::pugixml calmride_warnings)
