cmake_minimum_required(VERSION 3.18)
project(tturt LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)

# Eigen comes from the cmeel-eigen wheel, whose CMake config lives under
# <site-packages>/cmeel.prefix: add that below every prefix scikit-build-core gave us.
execute_process(COMMAND "${Python_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_path('purelib'))"
                OUTPUT_VARIABLE _tturt_purelib OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(_prefix IN LISTS CMAKE_PREFIX_PATH _tturt_purelib)
  if(EXISTS "${_prefix}/cmeel.prefix")
    list(APPEND CMAKE_PREFIX_PATH "${_prefix}/cmeel.prefix")
  endif()
endforeach()
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(pybind11 CONFIG REQUIRED)

# Core: math only, no I/O, no clocks, no LCM.
add_library(tturt_core STATIC
  cpp/src/vehicle.cpp
  cpp/src/tilt_servo.cpp
  cpp/src/thrusters.cpp
  cpp/src/controller.cpp
  cpp/src/plant.cpp
  cpp/src/simulator.cpp)
target_include_directories(tturt_core PUBLIC cpp/include)
target_link_libraries(tturt_core PUBLIC Eigen3::Eigen)
set_target_properties(tturt_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(tturt_core PRIVATE -Wall -Wextra -Wpedantic
  # -fPIC (the core goes into a Python module) makes GCC treat every exported function
  # as interposable and so never inline it within its own file, e.g. the RK4 stage
  # evaluation into Plant::Step. The core is never interposed: let GCC inline. No
  # -march=native, no -ffast-math: the build stays portable with IEEE semantics.
  $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)

pybind11_add_module(_core cpp/src/bindings.cpp)
target_link_libraries(_core PRIVATE tturt_core)
install(TARGETS _core LIBRARY DESTINATION tturt)
