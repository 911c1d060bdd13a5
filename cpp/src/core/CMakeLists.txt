# Core: math only, no I/O, no clocks, no LCM. The control folder adds its sources.
add_library(tturt_core ${_tturt_library_type}
  vehicle.cpp
  tilt_servo.cpp
  thrusters.cpp
  plant.cpp
  simulator.cpp
  batch.cpp
  scenario.cpp
  serialize.cpp)
target_include_directories(tturt_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/cpp/include>
                           PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
target_link_libraries(tturt_core PUBLIC Eigen3::Eigen)
set_target_properties(tturt_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(tturt_core PRIVATE -Wall -Wextra -Wpedantic
  # -fPIC (the core goes into a Python module) makes GCC treat every exported function
  # as interposable and so never inline it within its own file, e.g. the RK4 stage
  # evaluation into Plant::Step. The core is never interposed: let GCC inline. No
  # -march=native, no -ffast-math: the build stays portable with IEEE semantics.
  $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>
  # No fused multiply-add, whatever -march: it rounds once where the written arithmetic
  # rounds twice, and the batched engine's lanes equal the scalar plant only if both
  # round alike (batch.cpp).
  -ffp-contract=off
  # GCC and clang note that passing a 32-byte pack changes the ABI; no pack crosses a call
  # (sincos.hpp's and the packs' helpers are always inlined), so the note says nothing.
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wno-psabi>
  # Every function of the core starts on a 64-byte line, so that a hot loop's place in
  # the front end's fetch windows does not move with unrelated code before it: at GCC
  # 12's default 16 bytes, an unchanged scalar RK4 step with a CG offset ran at 1.9 or
  # 3.5 M steps/s depending on where the linker put it (the same instructions; AMD EPYC).
  $<$<CXX_COMPILER_ID:GNU,Clang>:-falign-functions=64>)
