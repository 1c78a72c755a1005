find_package(GTest REQUIRED)
include(GoogleTest)

function(calmride_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main calmride_warnings ${CALMRIDE_TEST_LIBS})
  target_compile_definitions(${name} PRIVATE CALMRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CALMRIDE_BIN="$<TARGET_FILE:calmride>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

set(CALMRIDE_TEST_LIBS calmride_scenarios calmride_output calmride_core)
calmride_test(test_scenarios test_scenarios.cpp test_route.cpp test_mutation.cpp test_opendrive.cpp)
target_link_libraries(test_scenarios PRIVATE pugixml::pugixml)
calmride_test(test_output test_output.cpp test_core.cpp)

set(CALMRIDE_TEST_LIBS calmride_planner)
calmride_test(test_planner test_comfort.cpp test_kinematics.cpp test_problem.cpp test_sickness.cpp)
target_include_directories(test_planner PRIVATE ${PROJECT_SOURCE_DIR}/planner/src)

set(CALMRIDE_TEST_LIBS calmride_planner_ipopt calmride_output PkgConfig::IPOPT)
calmride_test(test_ipopt test_ipopt.cpp test_receding.cpp)
target_include_directories(test_ipopt PRIVATE ${PROJECT_SOURCE_DIR}/planner/ipopt/src ${PROJECT_SOURCE_DIR}/planner/src ${PROJECT_SOURCE_DIR}/tracking/src)

set(CALMRIDE_TEST_LIBS nlohmann_json::nlohmann_json)
calmride_test(test_cli test_cli.cpp)
add_dependencies(test_cli calmride)

set(CALMRIDE_TEST_LIBS calmride_vehicle)
calmride_test(test_vehicle test_vehicle.cpp)

set(CALMRIDE_TEST_LIBS calmride_tracking calmride_drives calmride_output)
calmride_test(test_tracking test_tracking.cpp test_drive.cpp)
target_include_directories(test_tracking PRIVATE ${PROJECT_SOURCE_DIR}/drives/src ${PROJECT_SOURCE_DIR}/tracking/src)

set(CALMRIDE_TEST_LIBS calmride_render)
calmride_test(test_render test_render.cpp)
target_include_directories(test_render PRIVATE ${PROJECT_SOURCE_DIR}/render/src)

set(CALMRIDE_TEST_LIBS calmride_app)
calmride_test(test_sweep test_sweep.cpp test_drive_loop.cpp test_external_planner.cpp)

set(CALMRIDE_TEST_LIBS nlohmann_json::nlohmann_json)
calmride_test(test_fuzz test_fuzz.cpp)
add_dependencies(test_fuzz calmride)

set(CALMRIDE_TEST_LIBS calmride_planner_solver calmride_planner_ipopt)
calmride_test(test_solver test_solver.cpp)
target_include_directories(test_solver PRIVATE ${PROJECT_SOURCE_DIR}/planner/src)
