# Run directories (layout and file formats) and atomic writes.
add_library(calmride_output src/files.cpp src/run_directory.cpp)
target_include_directories(calmride_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calmride_output PUBLIC calmride_core calmride_planner calmride_tracking calmride_vehicle PRIVATE calmride_warnings)
