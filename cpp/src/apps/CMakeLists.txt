# The executables: thin shells (LCM loop, clock, signals) around the nodes.
# pip: installed in <site-packages>/tturt/bin; liblcm is in <site-packages>/lib (lcm wheel),
# libyaml-cpp in <site-packages>/cmeel.prefix/lib (cmeel-yaml-cpp wheel).
# Without Python: <prefix>/bin, the libraries in <prefix>/lib (RPATH $ORIGIN/../lib).
foreach(_app tturt-controller tturt-sim)
  string(REPLACE "-" "_" _source ${_app})
  add_executable(${_app} ${_source}.cpp)
  target_link_libraries(${_app} PRIVATE tturt_node lcm)
  target_compile_options(${_app} PRIVATE -Wall -Wextra -Wpedantic)
  target_compile_definitions(${_app} PRIVATE TTURT_VERSION="${PROJECT_VERSION}")  # --version
  if(TTURT_PYTHON)
    set_target_properties(${_app} PROPERTIES INSTALL_RPATH "$ORIGIN/../../lib;$ORIGIN/../../cmeel.prefix/lib")
    install(TARGETS ${_app} RUNTIME DESTINATION tturt/bin)
  else()
    set_target_properties(${_app} PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  endif()
endforeach()
