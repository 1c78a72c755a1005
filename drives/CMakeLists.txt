# Recorded motion: GPS + IMU logs, their Kalman reconstruction, synthetic logs; other planners' trajectories.
add_library(calmride_drives src/drive_log.cpp src/kalman.cpp src/reconstruct.cpp src/synth.cpp src/trajectory.cpp
  src/commonroad_solution.cpp)
target_include_directories(calmride_drives PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(calmride_drives PUBLIC calmride_planner calmride_scenarios calmride_core PRIVATE pugixml::pugixml calmride_warnings)
