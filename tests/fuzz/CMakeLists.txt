# libFuzzer targets (Clang, -DCLOTHCMP_FUZZ=ON; .ci/run builds them with ASan and UBSan in
# build-fuzz/ and runs each for a bounded time over the corpora here).
foreach(name scene_fuzzer run_dir_fuzzer baseline_fuzzer)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(scene_fuzzer PRIVATE clothcmp_core)
target_link_libraries(run_dir_fuzzer PRIVATE clothcmp_compare)
target_link_libraries(baseline_fuzzer PRIVATE clothcmp_compare)
target_compile_definitions(baseline_fuzzer PRIVATE CLOTHCMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
