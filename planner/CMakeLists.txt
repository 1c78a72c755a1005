add_library(calmride_planner
  src/comfort.cpp
  src/kinematics.cpp
  src/problem.cpp
  src/terms.cpp
  src/options.cpp
  src/plan.cpp
  src/integral.cpp
  src/receding.cpp
  src/derivative_check.cpp
  src/sickness.cpp)
target_include_directories(calmride_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(calmride_planner PUBLIC calmride_scenarios Eigen3::Eigen PRIVATE calmride_warnings)

# The Ipopt adapter: the only target that sees Ipopt.
add_library(calmride_planner_ipopt ipopt/src/ipopt_solver.cpp)
target_include_directories(calmride_planner_ipopt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/ipopt/include)
target_link_libraries(calmride_planner_ipopt PUBLIC calmride_planner PRIVATE PkgConfig::IPOPT calmride_warnings)

# calmride's own structured interior-point solver (banded KKT).
add_library(calmride_planner_solver solver/src/banded_ldlt.cpp solver/src/interior_point.cpp)
target_include_directories(calmride_planner_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/solver/include)
target_link_libraries(calmride_planner_solver PUBLIC calmride_planner PRIVATE calmride_warnings)
