// Ray marching over a periodic sampled height field, shared by the
// brute-force and the accelerated shadow tests of the physical reference
// (relief/stimuli/reference.h), so that both evaluate exactly the same samples.
//
// The march. A ray leaves sample p = (c0, r0) (view coordinates: c along
// the ray's major axis, r along the minor axis) toward a horizontal
// direction whose major component is sx = +-1 per step and minor
// component m per step (|m| <= 1), rising `rise` texels per step. Its
// j-th sample (j >= 1) lies on the major grid line c0 + sx j, at minor
// coordinate r0 + j m, where the height is interpolated linearly between
// the two neighbouring samples of that line:
//   h_j = a + f (b - a),  z_j = h0 + j rise,
// and the ray is blocked at the first j with h_j > z_j. That is every
// crossing of the ray with a grid line of the major axis (a DDA), at
// most sqrt(2) samples apart. Both shadow methods call RayHeight with the
// same arguments, so their decisions agree bit for bit.
//
// The bound. For the accelerated method, SweepBounds computes for every
// sample a conservative horizon: for the rays of a band of parallel lines
// one sample wide, the largest cell height near the line at each later
// column minus the rise to it, swept backward along the band in O(1) per
// column. Where the bound is below h0 (with a margin for rounding), no
// sample of the march from step J on can block the ray, so those samples
// are skipped; the samples before J, and every sample of rays the bound
// cannot clear, are marched exactly.
#ifndef RELIEF_STIMULI_INTERNAL_SHADOW_H_
#define RELIEF_STIMULI_INTERNAL_SHADOW_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace relief::stimuli::internal {

struct MarchView {
  /// data[r * n + c]: heights (texels, stored as float: half the memory
  /// traffic, and both methods read the same values) with the major axis
  /// contiguous (the field
  /// itself for x-major rays, its transpose for y-major rays).
  const float* data = nullptr;
  /// The same heights with the minor axis contiguous: other[c * n + r].
  const float* other = nullptr;
  int n = 0;
  bool transposed = false;  // major axis = the file's rows
  int sx = 1;               // step along the major axis, +-1
  double m = 0;             // minor step per major step, |m| <= 1
  double rise = 0;          // texels per step
  double step_length = 1;   // horizontal texels per step
};

/// The view for a horizontal direction (dir_x right, dir_y up; not both
/// 0) rising `rise_per_texel` texels per texel of horizontal travel, over
/// samples `spacing` texels apart. `h` and `h_transposed` are the n x n
/// heights and their transpose.
MarchView MakeView(const float* h, const float* h_transposed, int n,
                   double spacing, double dir_x, double dir_y,
                   double rise_per_texel);

/// View coordinates of the sample in file column `col`, row `row`.
inline void ToView(const MarchView& v, int col, int row, int* c0, int* r0) {
  if (v.transposed) {
    *c0 = row;
    *r0 = col;
  } else {
    *c0 = col;
    *r0 = row;
  }
}

/// floor(y) for |y| < 2^52, without a libm call (the project is built
/// for baseline x86-64, where std::floor is not inlined).
inline double FastFloor(double y) {
  const double t = double(int64_t(y));
  return t > y ? t - 1.0 : t;
}

inline int Wrap(int64_t i, int n) {
  if (i >= 0 && i < n) return int(i);
  int64_t r = i % n;
  if (r < 0) r += n;
  return int(r);
}

/// h_j of the march from (c0, r0): the one definition both methods use.
inline double RayHeight(const MarchView& v, int c0, int r0, int64_t j) {
  const int c = Wrap(int64_t(c0) + v.sx * j, v.n);
  const double y = double(r0) + double(j) * v.m;
  const double fl = FastFloor(y);
  const double f = y - fl;
  const int r = Wrap(int64_t(fl), v.n);
  const int r1 = r + 1 == v.n ? 0 : r + 1;
  const double a = v.data[size_t(r) * v.n + c];
  const double b = v.data[size_t(r1) * v.n + c];
  return a + f * (b - a);
}

/// z_j of the march from height h0.
inline double RayZ(const MarchView& v, double h0, int64_t j) {
  return h0 + double(j) * v.rise;
}

enum class MarchOutcome { kBlocked, kEscaped, kUndecided };

/// Tests samples j in [j_begin, j_end) in order: kBlocked (with *hit = j)
/// at the first j with RayHeight > RayZ; kEscaped at the first j with RayZ
/// > top (no later sample can block: every height is below top);
/// kUndecided when the range ends first. Adds the samples evaluated to
/// *steps.
inline MarchOutcome March(const MarchView& v, int c0, int r0, double h0,
                          int64_t j_begin, int64_t j_end, double top,
                          int64_t* hit, int64_t* steps) {
  for (int64_t j = j_begin; j < j_end; ++j) {
    const double z = RayZ(v, h0, j);
    if (z > top) {
      *steps += j - j_begin;
      return MarchOutcome::kEscaped;
    }
    if (RayHeight(v, c0, r0, j) > z) {
      *steps += j - j_begin + 1;
      *hit = j;
      return MarchOutcome::kBlocked;
    }
  }
  if (j_end > j_begin) *steps += j_end - j_begin;
  return MarchOutcome::kUndecided;
}

/// The steps J of the bound's levels: level L clears samples j >= kBoundJ[L].
inline constexpr int kBoundLevels = 5;
inline constexpr int kBoundJ[kBoundLevels] = {1, 2, 4, 8, 16};
/// No level clears the ray.
inline constexpr uint8_t kNoBound = 255;

/// Rounding margin (texels) for heights in [lo, hi] and rays of up to
/// `max_steps` steps: bounds and the escape height are widened by it.
double BoundMargin(double lo, double hi, double max_steps);

/// What SweepBounds finds for every sample (file order, n x n).
struct SweepResult {
  /// The lowest level L whose bound proves that no sample j >= kBoundJ[L]
  /// of the sample's march can block it, or kNoBound.
  std::vector<uint8_t> level;
  /// Where no level clears the ray: the step j at which the bound is
  /// largest, the likeliest occluder (0 when none), to be tested first.
  std::vector<int32_t> hint;
};

/// The last column offset the sweeps visit: beyond it every ray is above
/// every height in [lo, hi].
int64_t SweepTop(const MarchView& v, double lo, double hi, double margin);

/// The bounds of every sample for rays of `v` (v.rise > 0). `lo`, `hi`:
/// the heights' range; `margin` from BoundMargin. Multi-threaded over
/// bands; O(n (1 + |m|) (n + steps to clear the field)). Reuses the
/// storage of `result`.
void SweepBounds(const MarchView& v, double lo, double hi, double margin,
                 SweepResult* result);

/// The exact bound of an axis-aligned view (v.m == 0), line by line: a ray
/// from line `line` reads that line only, at its samples (f = 0), so
/// W(x) = max over j >= 1 of h(x + j) - j rise is the exact horizon of the
/// march. Calls visit(c, cleared, hint) for every sample of the line, c its
/// major index (physical), cleared when W < h0 - margin (no step can block
/// the ray), else hint = the step where W is attained.
template <typename Visit>
void SweepAxisLine(const MarchView& v, int64_t t_top, double margin, int line,
                   Visit&& visit) {
  const int n = v.n;
  const int sx = v.sx;
  const double rise = v.rise;
  const float* h = v.data + size_t(line) * n;
  double w = -1e300;
  int64_t arg = 0;
  // Physical column of t, stepped down with t.
  int c = Wrap(sx * t_top, n);
  auto step = [&](int64_t t) {
    const double first = double(h[c]) - rise;
    const double rest = w - rise;
    const bool take = first >= rest;
    w = take ? first : rest;
    arg = take ? t : arg;
    c -= sx;
    c += c < 0 ? n : 0;
    c -= c >= n ? n : 0;
  };
  // Columns beyond the samples: the recursion alone.
  int64_t t = t_top;
  for (; t > n; --t) step(t);
  for (; t >= 1; --t) {
    step(t);
    // The sample x = t - 1, in physical column c, is complete.
    const double h0 = h[c];
    if (w < h0 - margin) {
      visit(c, true, int64_t{0});
    } else {
      visit(c, false, std::min<int64_t>(arg - (t - 1), INT32_MAX));
    }
  }
}

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_SHADOW_H_
