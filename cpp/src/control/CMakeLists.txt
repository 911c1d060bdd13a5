# The controller's parts (the law, the allocator, the switching policies, the switching
# controller): part of tturt_core, the simulator closes the loop with them.
target_sources(tturt_core PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/law.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/allocator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/policy.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/controller.cpp)
