# The benchmark's bare RK4 (tools/benchmark.py's scalar limit): the Python module and the
# C++ tests link it; it is not in the core and not installed.
add_library(tturt_bench STATIC bare_rk4.cpp)
target_link_libraries(tturt_bench PUBLIC tturt_core)
target_include_directories(tturt_bench PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
set_target_properties(tturt_bench PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(tturt_bench PRIVATE -Wall -Wextra -Wpedantic $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)

# A native closed loop for perf (the wheel's _core is stripped): vehicle build only.
if(NOT TTURT_PYTHON)
  add_executable(tturt-profile-run profile_run.cpp)
  target_link_libraries(tturt-profile-run PRIVATE tturt_params)
  target_compile_options(tturt-profile-run PRIVATE -Wall -Wextra -Wpedantic)
endif()
