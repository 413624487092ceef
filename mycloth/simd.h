#pragma once
// AVX-512 helpers shared by mycloth's stages: packed xyz triples (Vec3 arrays seen as
// doubles) to and from structure of arrays, 8 points at a time.
#if defined(__AVX512F__)
#include <immintrin.h>

#include <algorithm>

namespace mycloth::simd {

// Lanes [first, first + 8) of the first `doubles` doubles.
inline __mmask8 lanes_below(int doubles, int first) {
  const int n = std::clamp(doubles - first, 0, 8);
  return static_cast<__mmask8>((1u << n) - 1);
}

// `count` (<= 8) packed triples at p as 8 x, y and z (lanes past count are 0).
inline void load_points(const double* p, int count, __m512d& x, __m512d& y, __m512d& z) {
  const int doubles = 3 * count;
  const __m512d v0 = _mm512_maskz_loadu_pd(lanes_below(doubles, 0), p);
  const __m512d v1 = _mm512_maskz_loadu_pd(lanes_below(doubles, 8), p + 8);
  const __m512d v2 = _mm512_maskz_loadu_pd(lanes_below(doubles, 16), p + 16);
  x = _mm512_permutex2var_pd(
      _mm512_permutex2var_pd(v0, _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0), v1),
      _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 10, 13), v2);
  y = _mm512_permutex2var_pd(
      _mm512_permutex2var_pd(v0, _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0), v1),
      _mm512_setr_epi64(0, 1, 2, 3, 4, 8, 11, 14), v2);
  z = _mm512_permutex2var_pd(
      _mm512_permutex2var_pd(v0, _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0), v1),
      _mm512_setr_epi64(0, 1, 2, 3, 4, 9, 12, 15), v2);
}

// The inverse: 8 x, y and z stored as `count` packed triples at p.
inline void store_points(double* p, int count, __m512d x, __m512d y, __m512d z) {
  const __m512d v0 = _mm512_permutex2var_pd(
      _mm512_permutex2var_pd(x, _mm512_setr_epi64(0, 8, 0, 1, 9, 0, 2, 10), y),
      _mm512_setr_epi64(0, 1, 8, 3, 4, 9, 6, 7), z);
  const __m512d v1 = _mm512_permutex2var_pd(
      _mm512_permutex2var_pd(x, _mm512_setr_epi64(0, 3, 11, 0, 4, 12, 0, 5), y),
      _mm512_setr_epi64(10, 1, 2, 11, 4, 5, 12, 7), z);
  const __m512d v2 = _mm512_permutex2var_pd(
      _mm512_permutex2var_pd(y, _mm512_setr_epi64(5, 0, 14, 6, 0, 15, 7, 0), x),
      _mm512_setr_epi64(0, 13, 2, 3, 14, 5, 6, 15), z);
  const int doubles = 3 * count;
  _mm512_mask_storeu_pd(p, lanes_below(doubles, 0), v0);
  _mm512_mask_storeu_pd(p + 8, lanes_below(doubles, 8), v1);
  _mm512_mask_storeu_pd(p + 16, lanes_below(doubles, 16), v2);
}

// The 8 values at v (lanes past count are 0) repeated three times each, as the three
// vectors of 24 doubles that match 8 packed triples: v0 v0 v0 v1 v1 v1 v2 v2 | ...
inline void triple(const double* v, int count, __m512d& t0, __m512d& t1, __m512d& t2) {
  const __m512d m = _mm512_maskz_loadu_pd(static_cast<__mmask8>((1u << count) - 1), v);
  t0 = _mm512_permutexvar_pd(_mm512_setr_epi64(0, 0, 0, 1, 1, 1, 2, 2), m);
  t1 = _mm512_permutexvar_pd(_mm512_setr_epi64(2, 3, 3, 3, 4, 4, 4, 5), m);
  t2 = _mm512_permutexvar_pd(_mm512_setr_epi64(5, 5, 6, 6, 6, 7, 7, 7), m);
}

}  // namespace mycloth::simd
#endif
