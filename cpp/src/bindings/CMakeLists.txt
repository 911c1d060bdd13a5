# The Python modules, installed in tturt/_ext (the package's bottom layer). Each binds one
# library; none imports a Python module of the package.
# _core: module.cpp and one expose_*.cpp per area. Installed modules find libyaml-cpp in
# <site-packages>/cmeel.prefix/lib (the wheel).
pybind11_add_module(_core module.cpp expose_model.cpp expose_controller.cpp expose_simulation.cpp
  expose_params.cpp expose_registry.cpp)
target_link_libraries(_core PRIVATE tturt_core tturt_params tturt_bench)
target_include_directories(_core PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../../cmeel.prefix/lib")
install(TARGETS _core LIBRARY DESTINATION tturt/_ext)

# _node: the daemons' logic, driven in process. libyaml-cpp in <site-packages>/cmeel.prefix/lib;
# liblcm in <site-packages>/lib (the lcm wheel).
pybind11_add_module(_node node_module.cpp)
target_link_libraries(_node PRIVATE tturt_node)
target_include_directories(_node PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
set_target_properties(_node PROPERTIES INSTALL_RPATH "$ORIGIN/../../lib;$ORIGIN/../../cmeel.prefix/lib")
install(TARGETS _node LIBRARY DESTINATION tturt/_ext)

# _bus: the live bus (tturt._bus.Listener), LCM's C++ API, apart from the daemons' logic.
pybind11_add_module(_bus bus_module.cpp)
target_link_libraries(_bus PRIVATE lcm)
set_target_properties(_bus PROPERTIES INSTALL_RPATH "$ORIGIN/../../lib")
install(TARGETS _bus LIBRARY DESTINATION tturt/_ext)
