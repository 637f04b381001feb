// The two passes of the image statistics (statistics.cc) over one chunk of
// values, in the scalar form (statistics.cc) and for AVX-512
// (statistics_avx512.cc, only called after a runtime CPU check). Both give
// the same bits: value i of a chunk goes to compensated lane i % 8, excluded
// values (mask entry 0, non-finite) add +0 to their lane, and every
// operation is one IEEE operation in the same order (that file is compiled
// with -ffp-contract=off). Plain data only, so that the AVX-512 file
// includes nothing whose inline functions other files share.
#ifndef RELIEF_STIMULI_INTERNAL_STATISTICS_PASS_H_
#define RELIEF_STIMULI_INTERNAL_STATISTICS_PASS_H_

#include <cstddef>
#include <cstdint>

namespace relief::stimuli::internal {

/// Eight compensated sums (Knuth's TwoSum: s + c is the lane's sum).
struct StatLanes {
  double s[8] = {};
  double c[8] = {};
};

/// Pass 1 over v[0, n) (mask: null, or n bytes, 0 = excluded): adds to
/// `sum` (the included values), `count`, `black` (included values <=
/// black_level), `in_mask` (values with a non-zero mask byte, finite or
/// not) and hist[i % 4][level] for every included value i, level =
/// lround(255 clamp(v, 0, 1)) (the scalar pass; the AVX-512 one spreads
/// the values over all kStatHistograms: only the sum over them counts).
inline constexpr int kStatHistograms = 8;
struct StatPass1 {
  StatLanes sum;
  int64_t count = 0;
  int64_t black = 0;
  int64_t in_mask = 0;
  // Bin 256: excluded values (not counted).
  uint32_t hist[kStatHistograms][257] = {};
};
void StatsPass1Scalar(const float* v, const uint8_t* mask, size_t n,
                      double black_level, StatPass1* out);
void StatsPass1Scalar(const double* v, const uint8_t* mask, size_t n,
                      double black_level, StatPass1* out);
void StatsPass1Avx512(const float* v, const uint8_t* mask, size_t n,
                      double black_level, StatPass1* out);
void StatsPass1Avx512(const double* v, const uint8_t* mask, size_t n,
                      double black_level, StatPass1* out);

/// The levels whose values pass 2 collects (at most 8; -1: none) and the
/// same as value intervals [lo, hi) (consecutive levels merged), in double
/// and, for float values, as the float intervals that hold the same floats.
struct StatTargets {
  int32_t levels[8] = {-1, -1, -1, -1, -1, -1, -1, -1};
  int intervals = 0;
  double lo[8] = {}, hi[8] = {};
  float lo_f[8] = {}, hi_f[8] = {};
};

/// Pass 2 over v[0, n): adds d^2 (compensated), d^3 and d^4 (plain sums in
/// the lanes s; c stays 0) to m2, m3, m4 (d = v - mean of the included
/// values, 0 for the others), and writes to hits[0, *n_hits) (room for n)
/// every included value whose level is one of the targets, in index order,
/// -0 as +0, and its level to hit_levels.
struct StatPass2 {
  StatLanes m2, m3, m4;
};
void StatsPass2Scalar(const float* v, const uint8_t* mask, size_t n,
                      double mean, const StatTargets& targets, StatPass2* out,
                      double* hits, int32_t* hit_levels, size_t* n_hits);
void StatsPass2Scalar(const double* v, const uint8_t* mask, size_t n,
                      double mean, const StatTargets& targets, StatPass2* out,
                      double* hits, int32_t* hit_levels, size_t* n_hits);
void StatsPass2Avx512(const float* v, const uint8_t* mask, size_t n,
                      double mean, const StatTargets& targets, StatPass2* out,
                      double* hits, int32_t* hit_levels, size_t* n_hits);
void StatsPass2Avx512(const double* v, const uint8_t* mask, size_t n,
                      double mean, const StatTargets& targets, StatPass2* out,
                      double* hits, int32_t* hit_levels, size_t* n_hits);

/// Pass 1's sum and pass 2's moments about `mean` in one pass over
/// v[0, n), without a mask, for finite values: adds to `sum` what
/// StatsPass1 would and to `out` what StatsPass2 would (no targets). For
/// a mean known before the sum (level_statistics.h).
void StatsSumAndMomentsScalar(const float* v, size_t n, double mean,
                              StatLanes* sum, StatPass2* out);
void StatsSumAndMomentsAvx512(const float* v, size_t n, double mean,
                              StatLanes* sum, StatPass2* out);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_STATISTICS_PASS_H_
