// Kernels for measure_throughput(): streaming division and square root over arrays in L1
// (the loads are far cheaper than the divider, which does both), and twelve independent
// chains of vector additions and multiplications (enough to cover their latency; without
// fast-math the compiler may not merge a chain's steps).
#include "bench/throughput.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

namespace clothcmp_bench {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kValues = 2048;
constexpr long kChainSteps = 20000;
constexpr int kChains = 12;
using Vector = double __attribute__((vector_size(64)));

// Best time in ns of `run` over `repeats` calls.
template <class F>
double best_ns(F run, int repeats) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto start = Clock::now();
    run();
    best = std::min(best, std::chrono::duration<double, std::nano>(Clock::now() - start).count());
  }
  return best;
}

__attribute__((noinline)) void divide(const double* a, const double* b, double* c) {
  for (int i = 0; i < kValues; ++i) c[i] = a[i] / b[i];
}
__attribute__((noinline)) void square_root(const double* a, double* c) {
  for (int i = 0; i < kValues; ++i) c[i] = std::sqrt(a[i]);
}
template <bool kMultiply>
__attribute__((noinline)) double chains(double step) {
  Vector acc[kChains];
  for (int k = 0; k < kChains; ++k) acc[k] = Vector{} + (1.0 + k * 1e-3);
  const Vector c = Vector{} + step;
  for (long i = 0; i < kChainSteps; ++i) {
    for (int k = 0; k < kChains; ++k) acc[k] = kMultiply ? acc[k] * c : acc[k] + c;
  }
  double sum = 0.0;
  for (int k = 0; k < kChains; ++k) sum += acc[k][0];
  return sum;
}

}  // namespace

Throughput measure_throughput() {
  std::vector<double> a(kValues), b(kValues), c(kValues);
  std::mt19937_64 random(1);
  std::uniform_real_distribution<double> uniform(0.5, 2.0);
  for (int i = 0; i < kValues; ++i) {
    a[i] = uniform(random);
    b[i] = uniform(random);
  }
  Throughput t;
  t.div = kValues / best_ns([&] { divide(a.data(), b.data(), c.data()); }, 300);
  t.sqrt = kValues / best_ns([&] { square_root(a.data(), c.data()); }, 300);
  constexpr double lanes = sizeof(Vector) / sizeof(double);
  volatile double sink = 0.0;
  t.add = kChains * lanes * kChainSteps / best_ns([&] { sink = chains<false>(1e-9); }, 30);
  t.mul = kChains * lanes * kChainSteps / best_ns([&] { sink = chains<true>(1.0000001); }, 30);
  (void)sink;
  return t;
}

}  // namespace clothcmp_bench
