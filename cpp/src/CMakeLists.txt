# One folder per target (docs/layout.md). cpp/src itself holds validate.hpp, the checks
# every target shares (private: not installed).
add_subdirectory(core)      # tturt_core: the model, the plant, the simulator, the descriptions
add_subdirectory(control)   # into tturt_core: the law, the allocator, the policies, the controller
add_subdirectory(params)    # tturt_params: the descriptions read and written as YAML
add_subdirectory(bench)     # tturt_bench: the benchmark's bare RK4 (not installed)
add_subdirectory(node)      # tturt_node: the daemons' logic
if(TTURT_PYTHON)
  add_subdirectory(bindings)  # the Python modules _core, _node, _bus
endif()
add_subdirectory(apps)      # tturt-controller, tturt-sim
set(TTURT_HAVE_SIGNING ${TTURT_HAVE_SIGNING} PARENT_SCOPE)
