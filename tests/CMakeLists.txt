find_package(GTest REQUIRED)
include(GoogleTest)

function(calmride_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main calmride_warnings ${CALMRIDE_TEST_LIBS})
  target_compile_definitions(${name} PRIVATE CALMRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CALMRIDE_BIN="$<TARGET_FILE:calmride>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# One executable per test file, named after it.
set(CALMRIDE_TEST_LIBS calmride_scenarios calmride_output calmride_core)
foreach(t test_scenarios test_route test_mutation test_opendrive test_commonroad test_world)
  calmride_test(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE pugixml::pugixml)
endforeach()
target_include_directories(test_opendrive PRIVATE ${PROJECT_SOURCE_DIR}/scenarios/src)
target_include_directories(test_commonroad PRIVATE ${PROJECT_SOURCE_DIR}/scenarios/src)
calmride_test(test_output test_output.cpp)
calmride_test(test_core test_core.cpp)

set(CALMRIDE_TEST_LIBS calmride_planner)
foreach(t test_comfort test_kinematics test_problem test_sickness)
  calmride_test(${t} ${t}.cpp)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/planner/src)
endforeach()

set(CALMRIDE_TEST_LIBS calmride_planner_ipopt calmride_output PkgConfig::IPOPT)
foreach(t test_ipopt test_receding)
  calmride_test(${t} ${t}.cpp)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/planner/ipopt/src ${PROJECT_SOURCE_DIR}/planner/src
                                           ${PROJECT_SOURCE_DIR}/tracking/src)
endforeach()

set(CALMRIDE_TEST_LIBS nlohmann_json::nlohmann_json)
calmride_test(test_cli test_cli.cpp)
add_dependencies(test_cli calmride)

set(CALMRIDE_TEST_LIBS calmride_vehicle)
calmride_test(test_vehicle test_vehicle.cpp)

set(CALMRIDE_TEST_LIBS calmride_tracking calmride_drives calmride_output)
foreach(t test_tracking test_drive)
  calmride_test(${t} ${t}.cpp)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/drives/src ${PROJECT_SOURCE_DIR}/tracking/src)
endforeach()

set(CALMRIDE_TEST_LIBS calmride_render)
calmride_test(test_render test_render.cpp)
target_include_directories(test_render PRIVATE ${PROJECT_SOURCE_DIR}/render/src)

set(CALMRIDE_TEST_LIBS calmride_app)
foreach(t test_sweep test_drive_loop test_external_planner test_fuzz_surfaces test_validation)
  calmride_test(${t} ${t}.cpp)
endforeach()

set(CALMRIDE_TEST_LIBS nlohmann_json::nlohmann_json)
calmride_test(test_fuzz test_fuzz.cpp)
add_dependencies(test_fuzz calmride)

set(CALMRIDE_TEST_LIBS calmride_planner_solver calmride_planner_ipopt)
calmride_test(test_solver test_solver.cpp)
target_include_directories(test_solver PRIVATE ${PROJECT_SOURCE_DIR}/planner/src)

# The MPC controller and its QP: white-box (tracking/src).
set(CALMRIDE_TEST_LIBS calmride_tracking)
calmride_test(test_mpc test_mpc.cpp)
target_include_directories(test_mpc PRIVATE ${PROJECT_SOURCE_DIR}/tracking/src)
