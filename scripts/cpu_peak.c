// The arithmetic peak of one core, measured: fp32 fused multiply-adds (VFMADD231PS), bf16
// dot products (VDPBF16PS: 2 multiply-adds per fp32 lane) and int8 dot products (VPDPBUSD: 4
// per int32 lane) on 512-bit registers, 16 independent accumulators so that throughput and
// not latency bounds the loop. Prints GFLOP/s (GOP/s for int8) per core; an instruction the
// CPU lacks prints "absent" (docs/benchmarks.md, "Reduced precision"):
//   gcc -O2 -mavx512f -mavx512bf16 -mavx512vnni scripts/cpu_peak.c -o cpu_peak && ./cpu_peak
#include <immintrin.h>
#include <stdio.h>
#include <time.h>

static double seconds(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

#define REPEAT16(X) X(0) X(1) X(2) X(3) X(4) X(5) X(6) X(7) X(8) X(9) X(10) X(11) X(12) X(13) X(14) X(15)
static const long kIterations = 100000000L;

// One peak function: 16 accumulators of `type` set by `zero`, each updated per iteration by
// `step(acc)`; `ops` operations per update; `reduce` keeps the result alive.
#define PEAK(name, type, zero, step, ops, reduce)                       \
  static double name(void) {                                            \
    type acc[16];                                                       \
    for (int i = 0; i < 16; ++i) acc[i] = zero;                         \
    const double start = seconds();                                     \
    for (long n = 0; n < kIterations; ++n) {                            \
      REPEAT16(step)                                                    \
    }                                                                   \
    const double elapsed = seconds() - start;                           \
    double sink = 0;                                                    \
    for (int i = 0; i < 16; ++i) sink += (double)reduce(acc[i]);        \
    if (sink == 12345.0) printf("%f\n", sink);                          \
    return (double)kIterations * 16 * (ops) / elapsed / 1e9;            \
  }

// fp32: 16 lanes x 2 (multiply, add).
#define FMA_STEP(i) acc[i] = _mm512_fmadd_ps(acc[i], _mm512_set1_ps(0.999999f), _mm512_set1_ps(1e-7f));
PEAK(fp32_peak, __m512, _mm512_set1_ps(1.0f), FMA_STEP, 16 * 2, _mm512_reduce_add_ps)
// bf16: 32 pairs x 2.
#define BF16_STEP(i)                                                                  \
  acc[i] = _mm512_dpbf16_ps(acc[i], (__m512bh)_mm512_set1_epi16(0x3f80),              \
                            (__m512bh)_mm512_set1_epi16(0x3380));
PEAK(bf16_peak, __m512, _mm512_setzero_ps(), BF16_STEP, 32 * 2, _mm512_reduce_add_ps)
// int8: 64 byte products x 2.
#define INT8_STEP(i) acc[i] = _mm512_dpbusd_epi32(acc[i], _mm512_set1_epi8(1), _mm512_set1_epi8(1));
PEAK(int8_peak, __m512i, _mm512_setzero_si512(), INT8_STEP, 64 * 2, _mm512_reduce_add_epi32)

int main(void) {
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx512f")) {
    printf("fp32 absent\nbf16 absent\nint8 absent\n");
    return 0;
  }
  printf("fp32 %.1f\n", fp32_peak());
  if (__builtin_cpu_supports("avx512bf16")) printf("bf16 %.1f\n", bf16_peak());
  else printf("bf16 absent\n");
  if (__builtin_cpu_supports("avx512vnni")) printf("int8 %.1f\n", int8_peak());
  else printf("int8 absent\n");
  return 0;
}
