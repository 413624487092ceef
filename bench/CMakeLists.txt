find_package(benchmark REQUIRED)
add_executable(clothcmp_bench step_bench.cpp throughput.cpp)
target_link_libraries(clothcmp_bench PRIVATE clothcmp_compare benchmark::benchmark)
target_compile_definitions(clothcmp_bench PRIVATE CLOTHCMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(clothcmp_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# The throughput kernels are built like mycloth's stages (mycloth/CMakeLists.txt), so the
# limit they give is the one those stages can reach.
set_source_files_properties(throughput.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
if(CLOTHCMP_NATIVE)
  set_property(SOURCE throughput.cpp APPEND PROPERTY COMPILE_OPTIONS
    -march=native -mprefer-vector-width=512)
endif()
