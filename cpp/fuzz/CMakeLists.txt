# libFuzzer targets (clang, -DTTURT_FUZZ=ON; the whole build then carries
# -fsanitize=fuzzer-no-link,address,undefined, set by .ci/run). Each runs as
#   build/cpp/fuzz/fuzz_messages tests/fuzz/messages -max_total_time=30
# from its seed corpus, which holds every input that once broke a daemon.
foreach(target fuzz_messages fuzz_yaml)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE tturt_node)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
