# LCM for the build without Python (TTURT_PYTHON=OFF) and for find_package(tturt).
#
# LCM's own CMake config when there is one (LCM >= 1.4 installs it: targets lcm,
# lcm-coretypes and lcm-gen, without a namespace); otherwise the headers and the library
# found directly. Debian 12's liblcm-dev (1.3.1) ships only lcm.pc, and that one needs
# glib's -dev packages for nothing: LCM's public headers do not include glib.
#
# Defines the targets lcm-coretypes (the headers the generated message types include)
# and lcm (the library, with those headers), and TTURT_LCM_VERSION where known.
# Set TTURT_LCM_REQUIRED before including it to make a missing LCM an error.
if(TARGET lcm-coretypes AND TARGET lcm)
  return()
endif()

find_package(lcm CONFIG QUIET)
if(TARGET lcm-coretypes AND TARGET lcm)
  set(TTURT_LCM_VERSION "${lcm_VERSION}")
  return()
endif()

find_path(TTURT_LCM_INCLUDE_DIR lcm/lcm-cpp.hpp DOC "LCM's include directory (holding lcm/lcm-cpp.hpp)")
find_library(TTURT_LCM_LIBRARY NAMES lcm DOC "LCM's library (liblcm)")
if(NOT TTURT_LCM_INCLUDE_DIR OR NOT TTURT_LCM_LIBRARY)
  if(TTURT_LCM_REQUIRED)
    message(FATAL_ERROR "tturt: LCM not found (lcm/lcm-cpp.hpp: ${TTURT_LCM_INCLUDE_DIR}, liblcm: "
                        "${TTURT_LCM_LIBRARY}). Debian: apt install liblcm-dev liblcm-bin; or build LCM "
                        "(https://lcm-proj.github.io/) and add its prefix to CMAKE_PREFIX_PATH.")
  endif()
  set(tturt_FOUND FALSE)
  set(tturt_NOT_FOUND_MESSAGE "LCM (lcm/lcm-cpp.hpp and liblcm) was not found")
  return()
endif()

set(TTURT_LCM_VERSION "")
if(EXISTS "${TTURT_LCM_INCLUDE_DIR}/lcm/lcm.h")
  file(STRINGS "${TTURT_LCM_INCLUDE_DIR}/lcm/lcm.h" _tturt_lcm_version_lines
       REGEX "^#define LCM_(MAJOR|MINOR|MICRO)_VERSION [0-9]+")
  foreach(_part MAJOR MINOR MICRO)
    string(REGEX MATCH "LCM_${_part}_VERSION ([0-9]+)" _match "${_tturt_lcm_version_lines}")
    list(APPEND TTURT_LCM_VERSION "${CMAKE_MATCH_1}")
  endforeach()
  list(JOIN TTURT_LCM_VERSION "." TTURT_LCM_VERSION)
  unset(_tturt_lcm_version_lines)
  unset(_match)
endif()

add_library(lcm-coretypes INTERFACE IMPORTED)
set_target_properties(lcm-coretypes PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${TTURT_LCM_INCLUDE_DIR}")
add_library(lcm UNKNOWN IMPORTED)
set_target_properties(lcm PROPERTIES IMPORTED_LOCATION "${TTURT_LCM_LIBRARY}"
                                     INTERFACE_LINK_LIBRARIES lcm-coretypes)
