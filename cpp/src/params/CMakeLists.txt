# Parameter files: the descriptions of the core (core/serialize.cpp) read and written as YAML.
add_library(tturt_params ${_tturt_library_type} yaml_reader.cpp yaml_values.cpp yaml_writer.cpp
  yaml_documenter.cpp)
target_link_libraries(tturt_params PUBLIC tturt_core PRIVATE yaml-cpp::yaml-cpp)
target_include_directories(tturt_params PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
set_target_properties(tturt_params PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(tturt_params PRIVATE -Wall -Wextra -Wpedantic)
