cmake_minimum_required(VERSION 3.18)
# The one version: python/tturt/_version.py's __version__ (pyproject.toml reads it too).
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/python/tturt/_version.py" _tturt_version_line REGEX "^__version__ *=")
string(REGEX MATCH "[0-9]+\\.[0-9]+(\\.[0-9]+)?" _tturt_version "${_tturt_version_line}")
if(NOT _tturt_version)
  message(FATAL_ERROR "tturt: no __version__ = \"X.Y.Z\" in python/tturt/_version.py")
endif()
project(tturt VERSION ${_tturt_version} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# ON (the default, `pip install .` through scikit-build-core): the Python modules and the
# daemons, against the wheels' Eigen (cmeel-eigen), LCM (lcm) and yaml-cpp (cmeel-yaml-cpp).
# OFF (the vehicle build, docs/vehicle-build.md): the core, the libraries and the daemons
# against the system's Eigen, LCM and yaml-cpp, no Python at all, with C++ tests (ctest)
# and an installed CMake package (find_package(tturt): tturt::core, tturt::node, ...).
option(TTURT_PYTHON "build the Python modules (pip install .); OFF: the C++ libraries and daemons alone" ON)

if(TTURT_PYTHON)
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
  set(_tturt_library_type STATIC)  # linked into the Python modules
else()
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  # Debian: libeigen3-dev, libyaml-cpp-dev, liblcm-dev and liblcm-bin (lcm-gen).
  find_package(Eigen3 3.4 REQUIRED CONFIG)
  find_package(yaml-cpp 0.7 REQUIRED CONFIG)
  if(NOT TARGET yaml-cpp::yaml-cpp)  # yaml-cpp before 0.8 names its target yaml-cpp
    add_library(yaml-cpp::yaml-cpp INTERFACE IMPORTED)
    set_target_properties(yaml-cpp::yaml-cpp PROPERTIES INTERFACE_LINK_LIBRARIES yaml-cpp)
  endif()
  set(TTURT_LCM_REQUIRED ON)
  include(cmake/tturtFindLCM.cmake)  # targets lcm, lcm-coretypes
  if(TARGET lcm-gen)
    set(TTURT_LCM_GEN $<TARGET_FILE:lcm-gen>)
    set(_tturt_lcm_gen_shown "LCM's CMake config in ${lcm_DIR}")
  else()
    find_program(TTURT_LCM_GEN lcm-gen DOC "LCM's code generator (Debian: liblcm-bin)")
    if(NOT TTURT_LCM_GEN)
      message(FATAL_ERROR "tturt: lcm-gen not found (Debian: apt install liblcm-bin)")
    endif()
    set(_tturt_lcm_gen_shown "${TTURT_LCM_LIBRARY}, lcm-gen ${TTURT_LCM_GEN}")
  endif()
  message(STATUS "tturt: without Python; Eigen ${Eigen3_VERSION}, yaml-cpp ${yaml-cpp_VERSION}, "
                 "LCM ${TTURT_LCM_VERSION} (${_tturt_lcm_gen_shown})")
  # Libraries: static unless -DBUILD_SHARED_LIBS=ON. Installed daemons and shared
  # libraries find theirs through their RPATH (and any outside the system's directories).
  set(_tturt_library_type "")
  set(CMAKE_INSTALL_RPATH_USE_LINK_PATH TRUE)
endif()

# --- LCM message types: generated at build time, never committed --------------
# Package `msgs` with prefix `tturt`: C++ tturt::msgs::*, Python tturt.msgs.*.
set(TTURT_LCM_TYPES
  lcmtypes/vehicle_state_t.lcm
  lcmtypes/setpoint_t.lcm
  lcmtypes/thrust_command_t.lcm
  lcmtypes/controller_status_t.lcm
  lcmtypes/rollouts_t.lcm)
set(TTURT_LCM_OUT ${CMAKE_CURRENT_BINARY_DIR}/lcmtypes)
if(TTURT_PYTHON)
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
else()
  # The C++ headers only, with whatever lcm-gen is found (Debian 12's is 1.3.1: the same
  # wire format and fingerprints as the wheel's 1.5.3).
  set(TTURT_LCM_CPP_HEADERS "")
  foreach(_type IN LISTS TTURT_LCM_TYPES)
    get_filename_component(_name ${_type} NAME_WE)
    set(_header ${TTURT_LCM_OUT}/tturt/msgs/${_name}.hpp)
    add_custom_command(
      OUTPUT ${_header}
      COMMAND ${TTURT_LCM_GEN} --cpp --cpp-std=c++11 --cpp-hpath ${TTURT_LCM_OUT} --package-prefix tturt
              ${CMAKE_CURRENT_SOURCE_DIR}/${_type}
      DEPENDS ${_type}
      COMMENT "lcm-gen ${_type}"
      VERBATIM)
    list(APPEND TTURT_LCM_CPP_HEADERS ${_header})
  endforeach()
  add_custom_target(tturt_msgs_headers ALL DEPENDS ${TTURT_LCM_CPP_HEADERS})
  add_library(tturt_msgs INTERFACE)
  add_dependencies(tturt_msgs tturt_msgs_headers)
  target_include_directories(tturt_msgs INTERFACE $<BUILD_INTERFACE:${TTURT_LCM_OUT}>)
  target_link_libraries(tturt_msgs INTERFACE lcm-coretypes)
endif()

# --- The libraries, modules and daemons, one folder per target ---------------------
add_subdirectory(cpp/src)

if(TTURT_PYTHON)
  # The shared data, beside the modules in the wheel (tturt/vehicles, presets, gains), as the
  # vehicle build puts it in <prefix>/share/tturt: one copy in the tree, data/.
  install(DIRECTORY data/vehicles data/presets data/gains DESTINATION tturt)
endif()

# --- Without Python: install and export, tests ------------------------------------
if(NOT TTURT_PYTHON)
  set_target_properties(tturt_core PROPERTIES EXPORT_NAME core)
  set_target_properties(tturt_params PROPERTIES EXPORT_NAME params)
  set_target_properties(tturt_msgs PROPERTIES EXPORT_NAME msgs)
  set_target_properties(tturt_node PROPERTIES EXPORT_NAME node)
  foreach(_lib tturt_core tturt_params tturt_node)
    # Shared libraries find each other beside themselves.
    set_target_properties(${_lib} PROPERTIES VERSION ${PROJECT_VERSION}
                          SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR} INSTALL_RPATH "$ORIGIN")
  endforeach()
  set(TTURT_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/tturt CACHE STRING
      "where tturtConfig.cmake is installed, relative to the prefix")
  set(TTURT_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/tturt)

  install(TARGETS tturt_core tturt_params tturt_msgs tturt_node tturt-controller tturt-sim
          EXPORT tturtTargets
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY cpp/include/tturt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
  install(FILES ${TTURT_LCM_CPP_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tturt/msgs)
  install(FILES ${TTURT_LCM_TYPES} DESTINATION ${TTURT_INSTALL_DATADIR}/lcmtypes)
  # The shipped vehicles (`--vehicle tturt-long`): the daemons look in
  # <prefix>/share/tturt/vehicles (cpp/src/apps/args.hpp). The configuration template too.
  install(DIRECTORY data/vehicles/ DESTINATION ${TTURT_INSTALL_DATADIR}/vehicles FILES_MATCHING PATTERN "*.yaml")
  # The controller presets (`controller: real-water`), looked up beside the vehicles.
  install(DIRECTORY data/presets/ DESTINATION ${TTURT_INSTALL_DATADIR}/presets FILES_MATCHING PATTERN "*.yaml")
  install(FILES config/controller.yaml DESTINATION ${TTURT_INSTALL_DATADIR}/config)

  install(EXPORT tturtTargets NAMESPACE tturt:: DESTINATION ${TTURT_INSTALL_CMAKEDIR})
  configure_package_config_file(cmake/tturtConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/tturtConfig.cmake
                                INSTALL_DESTINATION ${TTURT_INSTALL_CMAKEDIR}
                                PATH_VARS TTURT_INSTALL_DATADIR)
  # 0.x: a minor version may change the API.
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tturtConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tturtConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/tturtConfigVersion.cmake
                cmake/tturtFindLCM.cmake
          DESTINATION ${TTURT_INSTALL_CMAKEDIR})

  # C++ tests of the core, the parameter files, the node library and the installed
  # package (GoogleTest; Debian: libgtest-dev). -DBUILD_TESTING=OFF leaves them out.
  option(BUILD_TESTING "build the C++ tests (GoogleTest)" ON)
  if(BUILD_TESTING)
    enable_testing()
    add_subdirectory(cpp/tests)
  endif()

  # libFuzzer targets of the message handlers and the YAML readers (clang only; .ci/run
  # builds and runs them with the sanitizers).
  option(TTURT_FUZZ "build the libFuzzer targets (cpp/fuzz; clang)" OFF)
  if(TTURT_FUZZ)
    add_subdirectory(cpp/fuzz)
  endif()
endif()
