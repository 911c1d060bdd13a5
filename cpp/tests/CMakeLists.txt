# C++ tests (the build without Python: cmake -DTTURT_PYTHON=OFF, then ctest).
#   tturt_tests       GoogleTest cases of the core, the parameter files and the node library
#   tturt.install     cmake --install into <build>/cpp/tests/install
#   tturt.installed_* the installed daemons run (RPATH) and find the shipped vehicles
#   tturt.consumer    a C++ project built with find_package(tturt) against that install
#   tturt.profile_run_* the native profiling loop (cpp/src/bench) runs a scenario file, refuses bad ones
find_package(GTest 1.10 CONFIG QUIET)
if(NOT GTest_FOUND)
  find_package(GTest 1.10 MODULE)
endif()
if(NOT TARGET GTest::gtest_main)
  message(FATAL_ERROR "tturt: GoogleTest not found (Debian: apt install libgtest-dev), "
                      "or configure with -DBUILD_TESTING=OFF")
endif()
include(GoogleTest)

add_executable(tturt_tests
  test_vehicle.cpp
  test_actuators.cpp
  test_controller.cpp
  test_simulate.cpp
  test_batch.cpp
  test_sincos.cpp
  test_params.cpp
  test_node.cpp)
target_link_libraries(tturt_tests PRIVATE tturt_node tturt_bench GTest::gtest_main)
target_compile_definitions(tturt_tests PRIVATE TTURT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# test_sincos.cpp reads the core's private math (sincos.hpp, packs.hpp).
target_include_directories(tturt_tests PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src/core)
target_compile_options(tturt_tests PRIVATE -Wall -Wextra -Wpedantic $<$<CXX_COMPILER_ID:GNU,Clang>:-Wno-psabi>)
gtest_discover_tests(tturt_tests TEST_PREFIX "tturt." DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 120)

# The installed tree, in the build directory (removed first: no stale files), then what
# runs from it.
set(_prefix ${CMAKE_CURRENT_BINARY_DIR}/install)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/install_tree.cmake
     "file(REMOVE_RECURSE \"${_prefix}\")\n"
     "execute_process(COMMAND \"${CMAKE_COMMAND}\" --install \"${PROJECT_BINARY_DIR}\" --prefix \"${_prefix}\"\n"
     "                        --config \"\${CONFIG}\" RESULT_VARIABLE result)\n"
     "if(result)\n  message(FATAL_ERROR \"cmake --install failed: \${result}\")\nendif()\n")
add_test(NAME tturt.install COMMAND ${CMAKE_COMMAND} -DCONFIG=$<CONFIG> -P ${CMAKE_CURRENT_BINARY_DIR}/install_tree.cmake)
set_tests_properties(tturt.install PROPERTIES FIXTURES_SETUP tturt_installed)

set(_bin ${_prefix}/${CMAKE_INSTALL_BINDIR})
set(_data ${_prefix}/${CMAKE_INSTALL_DATADIR}/tturt)
# The shipped vehicle by name, the shipped configuration template: what a vehicle runs.
add_test(NAME tturt.installed_controller
         COMMAND ${_bin}/tturt-controller --config ${_data}/config/controller.yaml --vehicle tturt-long --print-config)
set_tests_properties(tturt.installed_controller PROPERTIES FIXTURES_REQUIRED tturt_installed
                     PASS_REGULAR_EXPRESSION "\n  length: 0\\.9\n")
# Half a second of simulated time on LCM's in-process provider (no network needed).
add_test(NAME tturt.installed_sim
         COMMAND ${_bin}/tturt-sim --vehicle tturt-long --lcm-url memq:// --duration 0.5 --eta0 0 0 0 0 0 0)
set_tests_properties(tturt.installed_sim PROPERTIES FIXTURES_REQUIRED tturt_installed TIMEOUT 30)

# A C++ project of its own: find_package(tturt) with the install's prefix.
set(_consumer_options -DCMAKE_PREFIX_PATH=${_prefix} -DCMAKE_BUILD_TYPE=$<CONFIG>)
if(CMAKE_CXX_COMPILER)
  list(APPEND _consumer_options -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
endif()
if(CMAKE_CXX_FLAGS)  # a sanitizer build's libraries need the consumer built the same way
  list(APPEND _consumer_options "-DCMAKE_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
       "-DCMAKE_EXE_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}")
endif()
add_test(NAME tturt.consumer
         COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 ${CMAKE_CURRENT_BINARY_DIR}/consumer --build-generator ${CMAKE_GENERATOR}
                 --build-options ${_consumer_options} --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
set_tests_properties(tturt.consumer PROPERTIES FIXTURES_REQUIRED tturt_installed TIMEOUT 300)

# The native profiling loop: a 2 s scenario is 2000 RK4 steps of 1 ms; bad input is one
# line and exit 2 (expect_refusal.cmake).
if(TARGET tturt-profile-run)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/profile_2s.yaml "simulation:\n  t_end: 2\n")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/profile_bad.yaml "simulation:\n  t_end: -2\n")
  add_test(NAME tturt.profile_run_steps COMMAND tturt-profile-run ${CMAKE_CURRENT_BINARY_DIR}/profile_2s.yaml 3)
  set_tests_properties(tturt.profile_run_steps PROPERTIES PASS_REGULAR_EXPRESSION "a run, 2000 RK4 steps")
  set(_refuse ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:tturt-profile-run>)
  set(_script -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_refusal.cmake)
  add_test(NAME tturt.profile_run_batch_steps COMMAND tturt-profile-run ${CMAKE_CURRENT_BINARY_DIR}/profile_2s.yaml 3 4)
  set_tests_properties(tturt.profile_run_batch_steps PROPERTIES PASS_REGULAR_EXPRESSION "batch of 3 runs on [a-z0-9]+: .*, 6000 RK4 steps")
  add_test(NAME tturt.profile_run_refuses_a_bad_file
           COMMAND ${_refuse} -DFILE=${CMAKE_CURRENT_BINARY_DIR}/profile_bad.yaml
                   "-DMESSAGE=^tturt-profile-run: .*profile_bad.yaml:2: simulation.t_end: must be > 0" ${_script})
  add_test(NAME tturt.profile_run_refuses_a_missing_file
           COMMAND ${_refuse} -DFILE=${CMAKE_CURRENT_BINARY_DIR}/no_such.yaml
                   "-DMESSAGE=^tturt-profile-run: .*no_such.yaml: cannot read" ${_script})
  add_test(NAME tturt.profile_run_refuses_bad_runs
           COMMAND ${_refuse} -DFILE=${CMAKE_CURRENT_BINARY_DIR}/profile_2s.yaml -DRUNS=12x
                   "-DMESSAGE=^tturt-profile-run: RUNS: must be a whole number" ${_script})
  add_test(NAME tturt.profile_run_refuses_bad_lanes
           COMMAND ${_refuse} -DFILE=${CMAKE_CURRENT_BINARY_DIR}/profile_2s.yaml -DRUNS=3 -DLANES=3
                   "-DMESSAGE=^tturt-profile-run: LANES: must be 0, 1, 2, 4 or 8, got '3'" ${_script})
endif()
