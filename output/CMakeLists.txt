add_library(calmride_output src/files.cpp)
target_include_directories(calmride_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calmride_output PUBLIC calmride_core PRIVATE calmride_warnings)
