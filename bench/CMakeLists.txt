find_package(benchmark REQUIRED)
add_executable(clothcmp_bench step_bench.cpp)
target_link_libraries(clothcmp_bench PRIVATE clothcmp_compare benchmark::benchmark)
