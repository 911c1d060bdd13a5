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
# The lcm wheel ships liblcm, lcm-gen and this config; its targets have no namespace.
find_package(lcm 1.5.3 REQUIRED CONFIG)
# yaml-cpp comes from the cmeel-yaml-cpp wheel (also a runtime dependency: a shared library).
find_package(yaml-cpp 0.8 REQUIRED CONFIG)
include(${LCM_USE_FILE})  # lcm_wrap_types

# Core: math only, no I/O, no clocks, no LCM.
add_library(tturt_core STATIC
  cpp/src/vehicle.cpp
  cpp/src/tilt_servo.cpp
  cpp/src/thrusters.cpp
  cpp/src/law.cpp
  cpp/src/allocator.cpp
  cpp/src/policy.cpp
  cpp/src/controller.cpp
  cpp/src/plant.cpp
  cpp/src/simulator.cpp
  cpp/src/scenario.cpp
  cpp/src/serialize.cpp
  cpp/src/bare_rk4.cpp)
target_include_directories(tturt_core PUBLIC cpp/include)
target_link_libraries(tturt_core PUBLIC Eigen3::Eigen)
set_target_properties(tturt_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(tturt_core PRIVATE -Wall -Wextra -Wpedantic
  # -fPIC (the core goes into a Python module) makes GCC treat every exported function
  # as interposable and so never inline it within its own file, e.g. the RK4 stage
  # evaluation into Plant::Step. The core is never interposed: let GCC inline. No
  # -march=native, no -ffast-math: the build stays portable with IEEE semantics.
  $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)

# Parameter files: the descriptions of the core (serialize.cpp) read and written as YAML.
add_library(tturt_params STATIC cpp/src/yaml_io.cpp)
target_link_libraries(tturt_params PUBLIC tturt_core PRIVATE yaml-cpp::yaml-cpp)
target_include_directories(tturt_params PRIVATE cpp/src)
set_target_properties(tturt_params PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(tturt_params PRIVATE -Wall -Wextra -Wpedantic)

# Installed modules find libyaml-cpp in <site-packages>/cmeel.prefix/lib (the wheel).
pybind11_add_module(_core cpp/src/bindings.cpp)
target_link_libraries(_core PRIVATE tturt_core tturt_params)
target_include_directories(_core PRIVATE cpp/src)
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib")
install(TARGETS _core LIBRARY DESTINATION tturt)

# --- LCM message types: generated at build time, never committed --------------
# Package `msgs` with prefix `tturt`: C++ tturt::msgs::*, Python tturt.msgs.*.
set(TTURT_LCM_TYPES
  lcmtypes/vehicle_state_t.lcm
  lcmtypes/setpoint_t.lcm
  lcmtypes/thrust_command_t.lcm
  lcmtypes/controller_status_t.lcm)
set(TTURT_LCM_OUT ${CMAKE_CURRENT_BINARY_DIR}/lcmtypes)
lcm_wrap_types(
  CPP_HEADERS TTURT_LCM_CPP_HEADERS
  CPP11
  PYTHON_SOURCES TTURT_LCM_PY_SOURCES
  PACKAGE_PREFIX tturt
  DESTINATION ${TTURT_LCM_OUT}
  ${TTURT_LCM_TYPES})
lcm_add_library(tturt_msgs CPP ${TTURT_LCM_CPP_HEADERS})
target_include_directories(tturt_msgs INTERFACE ${TTURT_LCM_OUT})
add_custom_target(tturt_msgs_python ALL DEPENDS ${TTURT_LCM_PY_SOURCES})
install(DIRECTORY ${TTURT_LCM_OUT}/tturt/msgs/ DESTINATION tturt/msgs FILES_MATCHING PATTERN "*.py")
install(DIRECTORY ${TTURT_LCM_OUT}/tturt/msgs/ DESTINATION tturt/include/tturt/msgs FILES_MATCHING PATTERN "*.hpp")
install(DIRECTORY lcmtypes/ DESTINATION tturt/lcmtypes FILES_MATCHING PATTERN "*.lcm")

# Java types for lcm-spy (the lcm wheel ships lcm.jar and lcm-spy), where a JDK is at hand.
find_package(Java 1.8 COMPONENTS Development QUIET)
find_file(TTURT_LCM_JAR lcm.jar PATHS ${CMAKE_PREFIX_PATH} ${_tturt_purelib} PATH_SUFFIXES share/java NO_DEFAULT_PATH)
if(Java_FOUND AND TTURT_LCM_JAR)
  include(UseJava)
  lcm_wrap_types(
    JAVA_SOURCES TTURT_LCM_JAVA_SOURCES
    PACKAGE_PREFIX tturt
    DESTINATION ${CMAKE_CURRENT_BINARY_DIR}/lcmtypes_java
    ${TTURT_LCM_TYPES})
  add_jar(tturt_msgs_jar SOURCES ${TTURT_LCM_JAVA_SOURCES} INCLUDE_JARS ${TTURT_LCM_JAR} OUTPUT_NAME tturt_msgs)
  install_jar(tturt_msgs_jar DESTINATION tturt/share/java)
else()
  message(STATUS "tturt: no JDK found: lcm-spy will list the TTURT channels without decoding them")
endif()

# --- The daemons' logic: the core plus messages, still no clock and no socket --
add_library(tturt_node STATIC
  cpp/src/node/signing.cpp
  cpp/src/node/config.cpp
  cpp/src/node/translators.cpp
  cpp/src/node/loop_stats.cpp
  cpp/src/node/controller_node.cpp
  cpp/src/node/sim_node.cpp)
target_link_libraries(tturt_node PUBLIC tturt_core tturt_params tturt_msgs)
target_include_directories(tturt_node PRIVATE cpp/src)
set_target_properties(tturt_node PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(tturt_node PRIVATE -Wall -Wextra -Wpedantic)
# Signed messages (node/signing.hpp) use OpenSSL's libcrypto (Debian: libssl-dev) where
# it is found; without it the daemons build and run unsigned and refuse a key file.
option(TTURT_SIGNING "sign messages with OpenSSL's libcrypto when it is found" ON)
if(TTURT_SIGNING)
  find_package(OpenSSL 3.0 COMPONENTS Crypto)
endif()
if(TTURT_SIGNING AND OPENSSL_CRYPTO_LIBRARY)
  target_link_libraries(tturt_node PRIVATE OpenSSL::Crypto)
  target_compile_definitions(tturt_node PRIVATE TTURT_HAVE_OPENSSL=1)
  message(STATUS "tturt: message signing with ${OPENSSL_CRYPTO_LIBRARY} (OpenSSL ${OPENSSL_VERSION})")
else()
  target_compile_definitions(tturt_node PRIVATE TTURT_HAVE_OPENSSL=0)
  message(WARNING "tturt: building WITHOUT message signing: OpenSSL's libcrypto >= 3.0 was not found "
                  "(or TTURT_SIGNING is OFF). Debian: apt install libssl-dev, then rebuild.")
endif()

pybind11_add_module(_node cpp/src/node_bindings.cpp)
target_link_libraries(_node PRIVATE tturt_node lcm)  # lcm: tturt._node.Listener
# liblcm in <site-packages>/lib (the lcm wheel), libyaml-cpp in <site-packages>/cmeel.prefix/lib.
set_target_properties(_node PROPERTIES INSTALL_RPATH "$ORIGIN/../lib;$ORIGIN/../cmeel.prefix/lib")
install(TARGETS _node LIBRARY DESTINATION tturt)

# --- The executables: thin shells (LCM loop, clock, signals) around the nodes ---
# Installed in <site-packages>/tturt/bin; liblcm is in <site-packages>/lib (lcm wheel),
# libyaml-cpp in <site-packages>/cmeel.prefix/lib (cmeel-yaml-cpp wheel).
foreach(_app tturt-controller tturt-sim)
  string(REPLACE "-" "_" _source ${_app})
  add_executable(${_app} cpp/src/apps/${_source}.cpp)
  target_link_libraries(${_app} PRIVATE tturt_node lcm)
  target_compile_options(${_app} PRIVATE -Wall -Wextra -Wpedantic)
  set_target_properties(${_app} PROPERTIES INSTALL_RPATH "$ORIGIN/../../lib;$ORIGIN/../../cmeel.prefix/lib")
  install(TARGETS ${_app} RUNTIME DESTINATION tturt/bin)
endforeach()
