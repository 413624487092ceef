#pragma once
// The machine's throughput of the operations that bound an explicit mycloth step, measured
// by small kernels compiled with the same flags as mycloth's stages (bench/CMakeLists.txt).
namespace clothcmp_bench {

struct Throughput {
  double sqrt = 0.0;  // square roots per ns (doubles, independent, vectorised)
  double div = 0.0;   // divisions per ns
  double add = 0.0;   // additions per ns
  double mul = 0.0;   // multiplications per ns
};

// Each figure is the best of many short runs on data in L1, so that other programs on
// this shared machine lower it as little as possible.
Throughput measure_throughput();

}  // namespace clothcmp_bench
