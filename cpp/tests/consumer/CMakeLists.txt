# A C++ user of the installed package: find_package(tturt), link tturt::node (and LCM).
# ctest builds and runs it against the tree installed by the test tturt.install.
cmake_minimum_required(VERSION 3.18)
project(tturt_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(tturt 0.4 REQUIRED)
message(STATUS "tturt ${tturt_VERSION}: data in ${tturt_DATA_DIR}, signing ${tturt_SIGNING}, shared ${tturt_SHARED}")

add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE tturt::node lcm)
target_compile_definitions(consumer PRIVATE TTURT_DATA_DIR="${tturt_DATA_DIR}")

enable_testing()
add_test(NAME consumer COMMAND consumer)
