add_library(calmride_tracking src/closed_loop.cpp src/gains.cpp src/reference.cpp src/controllers.cpp src/feasibility.cpp src/disturbances.cpp src/mpc.cpp src/qp.cpp src/world_verdict.cpp)
target_include_directories(calmride_tracking PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calmride_tracking PUBLIC calmride_planner calmride_vehicle Eigen3::Eigen PRIVATE calmride_warnings)
