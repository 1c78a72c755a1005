add_library(calmride_vehicle src/vehicle_params.cpp)
target_include_directories(calmride_vehicle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Bullet (double precision) is linked here once the physics world lands.
target_link_libraries(calmride_vehicle PUBLIC calmride_scenarios PRIVATE PkgConfig::BULLET calmride_warnings)
