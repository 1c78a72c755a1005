add_library(calmride_vehicle src/vehicle_params.cpp src/vehicle.cpp src/tire_vehicle.cpp src/manoeuvres.cpp src/steady_state.cpp)
target_include_directories(calmride_vehicle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Bullet (double precision) stays private: no Bullet type appears in the public headers.
target_link_libraries(calmride_vehicle PUBLIC calmride_scenarios Eigen3::Eigen PRIVATE PkgConfig::BULLET calmride_warnings)
