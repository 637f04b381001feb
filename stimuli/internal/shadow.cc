#include "shadow.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>

namespace relief::stimuli::internal {

MarchView MakeView(const float* h, const float* h_transposed, int n,
                   double spacing, double dir_x, double dir_y,
                   double rise_per_texel) {
  MarchView v;
  v.n = n;
  // File columns run with x, file rows against y.
  const double d_col = dir_x;
  const double d_row = -dir_y;
  if (std::abs(d_col) >= std::abs(d_row)) {
    v.data = h;
    v.other = h_transposed;
    v.transposed = false;
    v.sx = d_col > 0 ? 1 : -1;
    v.m = d_row / std::abs(d_col);
  } else {
    v.data = h_transposed;
    v.other = h;
    v.transposed = true;
    v.sx = d_row > 0 ? 1 : -1;
    v.m = d_col / std::abs(d_row);
  }
  v.step_length = spacing * std::sqrt(1.0 + v.m * v.m);
  v.rise = v.step_length * rise_per_texel;
  return v;
}

double BoundMargin(double lo, double hi, double max_steps) {
  const double scale = 1.0 + std::max(std::abs(lo), std::abs(hi));
  return scale * 1e-12 * (std::max(max_steps, 0.0) + 64.0);
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Axis-aligned rays: the exact bound, written out per sample.
void SweepAxis(const MarchView& v, int64_t t_top, double margin,
               SweepResult* result) {
  const int n = v.n;
  uint8_t* level = result->level.data();
  int32_t* hint = result->hint.data();
  tbb::parallel_for(
      tbb::blocked_range<int>(0, n, 4),
      [&](const tbb::blocked_range<int>& range) {
        for (int y = range.begin(); y < range.end(); ++y) {
          SweepAxisLine(
              v, t_top, margin, y, [&](int c, bool cleared, int64_t j) {
                const size_t index = v.transposed ? size_t(c) * n + size_t(y)
                                                  : size_t(y) * n + size_t(c);
                level[index] = cleared ? 0 : kNoBound;
                hint[index] = int32_t(j);
              });
        }
      });
}

// Any other direction. The sample in mirrored major column x (physical
// c0 = sx x mod n) and minor row y belongs to band U = y + K(x), K(x) =
// floor(-x m): its ray meets column t at minor coordinate y + (t - x) m,
// within [U + t m, U + 1 + t m) up to rounding, so its interpolations read
// rows U + k, k in [floor(t m - slack), floor(t m + 1 + slack) + 1] (three
// or four rows, the same k for every band). The bound of band U at column
// t is the largest height of those rows, and one bound per level (the
// first steps of a march are the least well bounded) is swept backward
// along t for all bands of a block at once.
//
// Kept as one function of about 110 lines on purpose: a block's state (the
// ring of column bounds, the per-level maxima and their arguments) lives
// through the whole backward sweep, and the steps of one column share it;
// split apart, every column of every block would pass it through a call.
void SweepBands(const MarchView& v, int64_t t_top, double margin,
                SweepResult* result) {
  constexpr int kRing = 32;  // > the largest J, a power of two
  static_assert(kRing > kBoundJ[kBoundLevels - 1] &&
                (kRing & (kRing - 1)) == 0);
  const int n = v.n;
  const int sx = v.sx;
  const double rise = v.rise;
  const double m = v.m;
  // Slack on minor coordinates, far above their rounding errors (~1e-12
  // for coordinates up to 1e4).
  const double slack = 1e-6;
  std::vector<int64_t> k_of_x(n);
  int64_t k_min = 0, k_max = 0;
  for (int x = 0; x < n; ++x) {
    k_of_x[x] = int64_t(std::floor(-double(x) * m));
    k_min = x == 0 ? k_of_x[x] : std::min(k_min, k_of_x[x]);
    k_max = x == 0 ? k_of_x[x] : std::max(k_max, k_of_x[x]);
  }
  const int64_t u_min = k_min;
  const int64_t bands = (k_max + n - 1) - k_min + 1;
  constexpr int64_t kBlock = 256;
  uint8_t* level = result->level.data();
  int32_t* hint = result->hint.data();
  tbb::parallel_for(
      tbb::blocked_range<int64_t>(0, (bands + kBlock - 1) / kBlock, 1),
      [&](const tbb::blocked_range<int64_t>& blocks) {
        std::vector<double> w(size_t(kBoundLevels) * kBlock);
        std::vector<double> ring(size_t(kRing) * kBlock);
        std::vector<int64_t> arg(kBlock);
        std::vector<double> ext(kBlock + 4);
        for (int64_t block = blocks.begin(); block < blocks.end(); ++block) {
          const int64_t b0 = u_min + block * kBlock;  // first band
          const int bs = int(std::min<int64_t>(kBlock, u_min + bands - b0));
          std::fill(w.begin(), w.end(), -kInf);
          std::fill(arg.begin(), arg.end(), 0);
          int c = Wrap(sx * t_top, n);  // physical column of t
          for (int64_t t = t_top; t >= 1; --t) {
            const float* col = v.other + size_t(c) * n;
            const double tm = double(t) * m;
            const int64_t k_lo = int64_t(FastFloor(tm - slack));
            const int64_t k_hi = int64_t(FastFloor(tm + 1.0 + slack)) + 1;
            const int span = int(k_hi - k_lo + 1);
            int r = Wrap(b0 + k_lo, n);
            for (int i = 0; i < bs + span - 1; ++i) {
              ext[i] = col[r];
              if (++r == n) r = 0;
            }
            double* cb = &ring[size_t(t & (kRing - 1)) * kBlock];
            if (span == 3) {
              for (int i = 0; i < bs; ++i) {
                cb[i] = std::max(std::max(ext[i], ext[i + 1]), ext[i + 2]);
              }
            } else {
              for (int i = 0; i < bs; ++i) {
                cb[i] = std::max(std::max(ext[i], ext[i + 1]),
                                 std::max(ext[i + 2], ext[i + 3]));
              }
            }
            c -= sx;
            if (c < 0) c += n;
            if (c >= n) c -= n;
            // W_J(x) = max over j >= J of cb(x + j) - j rise, x = t - 1.
            const int64_t x = t - 1;
            for (int i = 0; i < bs; ++i) {
              const double first = cb[i] - rise;
              const double rest = w[i] - rise;
              const bool take = first >= rest;
              w[i] = take ? first : rest;
              arg[i] = take ? t : arg[i];
            }
            for (int l = 1; l < kBoundLevels; ++l) {
              const int j = kBoundJ[l];
              if (x + j > t_top) continue;
              const double* src = &ring[size_t((x + j) & (kRing - 1)) * kBlock];
              double* wl = &w[size_t(l) * kBlock];
              const double drop = j * rise;
              for (int i = 0; i < bs; ++i) {
                wl[i] = std::max(src[i] - drop, wl[i] - rise);
              }
            }
            if (x >= n) continue;
            // The samples of column x in this block's bands; c is now the
            // physical column of x.
            const float* line = v.other + size_t(c) * n;
            const int64_t k = k_of_x[x];
            const int64_t y_begin = std::max<int64_t>(0, b0 - k);
            const int64_t y_end = std::min<int64_t>(n, b0 + bs - k);
            for (int64_t y = y_begin; y < y_end; ++y) {
              const int i = int(y + k - b0);
              const double h0 = line[y];
              uint8_t lv = kNoBound;
              for (int l = 0; l < kBoundLevels; ++l) {
                if (w[size_t(l) * kBlock + i] < h0 - margin) {
                  lv = uint8_t(l);
                  break;
                }
              }
              const size_t index = v.transposed ? size_t(c) * n + size_t(y)
                                                : size_t(y) * n + size_t(c);
              level[index] = lv;
              hint[index] =
                  lv == kNoBound
                      ? int32_t(std::min<int64_t>(arg[i] - x, INT32_MAX))
                      : 0;
            }
          }
        }
      });
}

}  // namespace

int64_t SweepTop(const MarchView& v, double lo, double hi, double margin) {
  // Beyond kmax steps every ray is above every height.
  const int64_t kmax = int64_t(std::ceil((hi - lo + 2 * margin) / v.rise)) + 2;
  return int64_t(v.n - 1) + kmax + kBoundJ[kBoundLevels - 1];
}

void SweepBounds(const MarchView& v, double lo, double hi, double margin,
                 SweepResult* result) {
  const size_t count = size_t(v.n) * v.n;
  result->level.resize(count);
  result->hint.resize(count);
  if (!(v.rise > 0)) {
    std::fill(result->level.begin(), result->level.end(), kNoBound);
    std::fill(result->hint.begin(), result->hint.end(), 0);
    return;
  }
  const int64_t t_top = SweepTop(v, lo, hi, margin);
  if (v.m == 0.0) {
    SweepAxis(v, t_top, margin, result);  // writes every sample
  } else {
    SweepBands(v, t_top, margin, result);  // every sample is in one band
  }
}

}  // namespace relief::stimuli::internal
