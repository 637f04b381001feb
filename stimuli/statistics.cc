#include "relief/stimuli/statistics.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>

#include "internal/kernels.h"
#include "internal/level_statistics.h"
#include "internal/statistics_pass.h"
#include "relief/base/check.h"
#include "relief/base/format.h"
#include "relief/base/stage_timer.h"
#include "relief/base/text.h"

namespace relief::stimuli {

bool StatisticsOptions::IsValid(std::string* why) const {
  why = ReasonSink(why);
  if (!(black_level >= 0.0 && black_level <= 1.0)) {
    *why = "black level " + ::relief::FormatShortest(black_level) +
           " is outside [0, 1]";
    return false;
  }
  return true;
}

double PercentileOfSorted(const std::vector<double>& sorted, double q) {
  const double h = (sorted.size() - 1) * std::clamp(q, 0.0, 100.0) / 100.0;
  const size_t lo = static_cast<size_t>(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  return sorted[lo] + (h - lo) * (sorted[lo + 1] - sorted[lo]);
}

namespace {

// How the statistics are computed: two passes over the values, no copy of
// them (docs/PERFORMANCE.md, "Statistics").
//
// Pass 1: the count, the sum, the blackshot count and the 256-bin
//   histogram (bin = lround(255 clamp(v, 0, 1)), a monotonic function of
//   v). The histogram gives the bin of every order statistic that the
//   three percentiles interpolate between (ranks floor(h) and floor(h) + 1,
//   h = (n - 1) q / 100), and its rank inside the bin.
// Pass 2: the central moments about the mean of pass 1, and the values of
//   those few bins (collected as distinct values with counts while there
//   are few, else as values); selection among them gives each order
//   statistic exactly: the percentiles are the values a full sort gives,
//   bit for bit.
//
// The sum and the second moment are compensated (Knuth's TwoSum) in eight
// lanes over chunks of kChunk values, each chunk's lanes folded into a
// double-double, and the chunks added in chunk order: the result does not
// depend on the number of threads or on the instruction set, and a sum of
// non-negative terms is within about 2 ulps of the exact sum whatever the
// count (a long double loop, as before, has up to n ulps of long double:
// 1e-12 relative for 16 million values). The third and fourth moments
// (skewness, kurtosis) are plain sums of 2,048 terms per lane and chunk:
// within 2048 ulps (2.3e-13) relative of the terms' magnitude.
constexpr size_t kChunk = size_t{1} << 14;
// Fewer chunks than this are summed on the calling thread: for a 256 x 256
// image (4 chunks) handing them to threads cost more CPU time than the
// sums (docs/PERFORMANCE.md, "Statistics of a render from levels").
constexpr size_t kMinParallelChunks = 8;
// Values per batch: 32-bit counts cannot overflow within one.
constexpr size_t kBatch = size_t{1} << 30;
// Distinct values a selection bin keeps with counts before it keeps values.
constexpr size_t kMaxDistinct = 32;

// A double-double accumulator: s + c is the sum.
struct Compensated {
  double s = 0, c = 0;
  void Add(double x) {
    const double t = s + x;
    const double z = t - s;
    c += (s - (t - z)) + (x - z);
    s = t;
  }
  void Add(const Compensated& o) {
    Add(o.s);
    c += o.c;
  }
  double Value() const { return s + c; }
};

Compensated Fold(const internal::StatLanes& l) {
  Compensated r;
  for (int j = 0; j < 8; ++j) r.Add(l.s[j]);
  for (int j = 0; j < 8; ++j) r.c += l.c[j];
  return r;
}

inline void LaneAdd(internal::StatLanes* l, int j, double x) {
  const double t = l->s[j] + x;
  const double z = t - l->s[j];
  l->c[j] += (l->s[j] - (t - z)) + (x - z);
  l->s[j] = t;
}

inline bool Included(const uint8_t* mask, size_t i, double x) {
  return (!mask || mask[i]) &&
         std::abs(x) <= std::numeric_limits<double>::max();
}

// lround(255 clamp(x, 0, 1)) (halves away from 0), as the AVX-512 pass.
inline int Level(double x) {
  const double y = 255.0 * std::min(std::max(x, 0.0), 1.0);
  const int t = int(y);
  return t + (y - t >= 0.5);
}

// The scalar passes: blocks of 32 values in four rows of eight, as the
// AVX-512 ones (statistics_pass.h).
template <typename T>
void Pass1Scalar(const T* v, const uint8_t* mask, size_t n, double black_level,
                 internal::StatPass1* out) {
  for (size_t i = 0; i < n; i += 32) {
    double row[4][8];
    for (int r = 0; r < 4; ++r) {
      for (int j = 0; j < 8; ++j) {
        const size_t k = i + 8 * r + j;
        const double x = k < n ? double(v[k]) : 0.0;
        const bool ok = k < n && Included(mask, k, x);
        out->in_mask += k < n && (!mask || mask[k]);
        row[r][j] = ok ? x : 0.0;
        if (!ok) continue;
        ++out->count;
        out->black += x <= black_level;
        ++out->hist[j & 3][Level(x)];
      }
    }
    for (int j = 0; j < 8; ++j) {
      LaneAdd(&out->sum, j, ((row[0][j] + row[1][j]) + row[2][j]) + row[3][j]);
    }
  }
}

template <typename T>
void Pass2Scalar(const T* v, const uint8_t* mask, size_t n, double mean,
                 const internal::StatTargets& targets, internal::StatPass2* out,
                 double* hits, int32_t* hit_levels, size_t* n_hits) {
  const int32_t* levels = targets.levels;
  for (size_t i = 0; i < n; i += 32) {
    double d2[4][8];
    for (int r = 0; r < 4; ++r) {
      for (int j = 0; j < 8; ++j) {
        const size_t k = i + 8 * r + j;
        const double x = k < n ? double(v[k]) : 0.0;
        const bool ok = k < n && Included(mask, k, x);
        const double d = ok ? x - mean : 0.0;
        d2[r][j] = d * d;
        out->m3.s[j] += d2[r][j] * d;
        out->m4.s[j] += d2[r][j] * d2[r][j];
        if (!ok) continue;
        const int level = Level(x);
        for (int t = 0; t < 8; ++t) {
          if (levels[t] == level) {
            hit_levels[*n_hits] = level;
            hits[(*n_hits)++] = x + 0.0;  // +0 for -0
            break;
          }
        }
      }
    }
    for (int j = 0; j < 8; ++j) {
      LaneAdd(&out->m2, j, ((d2[0][j] + d2[1][j]) + d2[2][j]) + d2[3][j]);
    }
  }
}

}  // namespace

namespace internal {

void StatsSumAndMomentsScalar(const float* v, size_t n, double mean,
                              StatLanes* sum, StatPass2* out) {
  for (size_t i = 0; i < n; i += 32) {
    double row[4][8], d2[4][8];
    for (int r = 0; r < 4; ++r) {
      for (int j = 0; j < 8; ++j) {
        const size_t k = i + 8 * r + j;
        row[r][j] = k < n ? double(v[k]) : 0.0;
        const double d = k < n ? row[r][j] - mean : 0.0;
        d2[r][j] = d * d;
        out->m3.s[j] += d2[r][j] * d;
        out->m4.s[j] += d2[r][j] * d2[r][j];
      }
    }
    for (int j = 0; j < 8; ++j) {
      LaneAdd(sum, j, ((row[0][j] + row[1][j]) + row[2][j]) + row[3][j]);
      LaneAdd(&out->m2, j, ((d2[0][j] + d2[1][j]) + d2[2][j]) + d2[3][j]);
    }
  }
}

void StatsPass1Scalar(const float* v, const uint8_t* mask, size_t n,
                      double black_level, StatPass1* out) {
  Pass1Scalar(v, mask, n, black_level, out);
}
void StatsPass1Scalar(const double* v, const uint8_t* mask, size_t n,
                      double black_level, StatPass1* out) {
  Pass1Scalar(v, mask, n, black_level, out);
}
void StatsPass2Scalar(const float* v, const uint8_t* mask, size_t n,
                      double mean, const StatTargets& targets, StatPass2* out,
                      double* hits, int32_t* hit_levels, size_t* n_hits) {
  Pass2Scalar(v, mask, n, mean, targets, out, hits, hit_levels, n_hits);
}
void StatsPass2Scalar(const double* v, const uint8_t* mask, size_t n,
                      double mean, const StatTargets& targets, StatPass2* out,
                      double* hits, int32_t* hit_levels, size_t* n_hits) {
  Pass2Scalar(v, mask, n, mean, targets, out, hits, hit_levels, n_hits);
}

}  // namespace internal

namespace {

// The smallest value v >= 0 of type T with Level(v) >= k (k in [1, 255]),
// by bisection over the ordered bits of non-negative values in [0, 1].
template <typename T, typename Bits>
T LevelStart(int k) {
  Bits lo = 0, hi = std::bit_cast<Bits>(T(1));
  while (lo < hi) {
    const Bits mid = lo + (hi - lo) / 2;
    if (Level(double(std::bit_cast<T>(mid))) >= k) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  return std::bit_cast<T>(lo);
}

// The targets' levels as value intervals: runs of consecutive levels
// k .. j as [start(k), start(j + 1)), level 0 from -infinity, 255 to
// +infinity (values outside [0, 1] take the end levels).
void SetIntervals(internal::StatTargets* t) {
  std::vector<int> levels;
  for (int32_t l : t->levels) {
    if (l >= 0) levels.push_back(l);
  }
  std::sort(levels.begin(), levels.end());
  const double inf = std::numeric_limits<double>::infinity();
  t->intervals = 0;
  for (size_t a = 0; a < levels.size();) {
    size_t b = a;
    while (b + 1 < levels.size() && levels[b + 1] == levels[b] + 1) ++b;
    const int first = levels[a], last = levels[b];
    const int i = t->intervals++;
    t->lo[i] = first == 0 ? -inf : LevelStart<double, uint64_t>(first);
    t->hi[i] = last == 255 ? inf : LevelStart<double, uint64_t>(last + 1);
    t->lo_f[i] = first == 0 ? -float(inf) : LevelStart<float, uint32_t>(first);
    t->hi_f[i] =
        last == 255 ? float(inf) : LevelStart<float, uint32_t>(last + 1);
    a = b + 1;
  }
}

// The values of one selection bin: distinct values with their counts while
// there are at most kMaxDistinct of them (ties, quantised images), else
// every value.
class BinValues {
 public:
  void Add(double x, int64_t count = 1) {
    if (overflow_) {
      all_.insert(all_.end(), size_t(count), x);
      return;
    }
    for (auto& [value, c] : distinct_) {
      if (value == x) {
        c += count;
        return;
      }
    }
    distinct_.emplace_back(x, count);
    if (distinct_.size() > kMaxDistinct) {
      overflow_ = true;
      for (const auto& [value, c] : distinct_) {
        all_.insert(all_.end(), size_t(c), value);
      }
      distinct_.clear();
    }
  }
  void Merge(const BinValues& o) {
    for (const auto& [value, c] : o.distinct_) Add(value, c);
    for (double x : o.all_) Add(x);
  }
  // The r-th smallest value (0-based; r < the count of values).
  double Select(int64_t r) {
    if (overflow_) {
      std::nth_element(all_.begin(), all_.begin() + r, all_.end());
      return all_[size_t(r)];
    }
    std::sort(distinct_.begin(), distinct_.end());
    for (const auto& [value, c] : distinct_) {
      if (r < c) return value;
      r -= c;
    }
    return distinct_.back().first;  // not reached for a valid r
  }

 private:
  std::vector<std::pair<double, int64_t>> distinct_;
  std::vector<double> all_;
  bool overflow_ = false;
};

template <typename T>
class Computer {
 public:
  Computer(const T* values, size_t n, const uint8_t* mask, size_t mask_size,
           const StatisticsOptions& options)
      : v_(values),
        mask_(mask),
        black_level_(options.black_level),
        avx512_(internal::ActiveIsa() == internal::Isa::kAvx512) {
    // Values past the end of a non-empty mask are outside the object.
    n_ = mask ? std::min(n, mask_size) : n;
    chunks_ = (n_ + kChunk - 1) / kChunk;
  }

  // The counts, histogram and selection bins from the levels of `frame`
  // (LevelStatistics), the sums from the values in one pass;
  // levels_failed() after Run: the values were found not to be the
  // levels' (the statistics are then to be taken without a frame).
  void SetFrame(const internal::LevelFrame* frame) { frame_ = frame; }
  bool levels_failed() const { return levels_failed_; }

  ImageStatistics Run();

 private:
  // Runs body(chunk) for chunks [first, last), in parallel when there are
  // enough to pay for the threads (kMinParallelChunks; the chunks are the
  // same either way, and so are the bits).
  template <typename Body>
  void ForChunks(size_t first, size_t last, const Body& body) const {
    if (last - first < kMinParallelChunks) {
      for (size_t c = first; c < last; ++c) body(c);
      return;
    }
    tbb::parallel_for(tbb::blocked_range<size_t>(first, last, 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t c = r.begin(); c < r.end(); ++c) body(c);
                      });
  }
  size_t Begin(size_t c) const { return c * kChunk; }
  size_t Size(size_t c) const {
    return std::min(n_, (c + 1) * kChunk) - c * kChunk;
  }
  const uint8_t* MaskAt(size_t c) const {
    return mask_ ? mask_ + Begin(c) : nullptr;
  }

  void Pass1();
  bool Pass1Levels();
  bool MomentsAgreeWithLevels(double mean) const;
  void Pass2(double mean, const internal::StatTargets& targets);
  // The values of the selection bins from the level counts, sorted.
  void LevelBins(const internal::StatTargets& targets);
  double SelectLevel(int slot, int64_t r) const;

  const T* v_;
  const uint8_t* mask_;
  double black_level_;
  bool avx512_;
  size_t n_ = 0, chunks_ = 0;

  int64_t count_ = 0, black_ = 0, in_mask_ = 0;
  std::array<int64_t, 256> histogram_{};
  std::vector<Compensated> sum_, m2_, m3_, m4_;  // per chunk
  std::array<BinValues, 8> bins_;                // per selection level
  const internal::LevelFrame* frame_ = nullptr;
  bool levels_failed_ = false;
  double levels_mean_ = 0;  // the moments of Pass1Levels are about it
  // With frame_: the distinct values of each selection bin, with counts.
  std::array<std::vector<std::pair<double, int64_t>>, 8> level_bins_;
};

// sum / n to double-double precision, rounded once.
double MeanOf(const Compensated& sum, int64_t n) {
  const double nd = double(n);
  const double q = sum.s / nd;
  return q + (std::fma(-q, nd, sum.s) + sum.c) / nd;
}

// A double-double sum of c_k x_k over the levels in use (x = f(value)),
// each product exact (an FMA gives its rounding error): the exact sum to
// about 2^-100 relative.
template <typename F>
Compensated LevelSum(const internal::LevelFrame& frame, const F& f) {
  Compensated sum;
  for (size_t k = 0; k < frame.level_value.size(); ++k) {
    const double c = double(frame.level_count[k]);
    if (c == 0) continue;
    const double x = f(double(frame.level_value[k]));
    const double p = c * x;
    sum.Add(p);
    sum.c += std::fma(c, x, -p);
  }
  return sum;
}

// Whether the double-double sums a and b (of non-negative terms) agree to
// 2^-50 relative: far more than their rounding, far less than one pixel
// changed by a gray level (docs/PERFORMANCE.md).
bool Agree(const Compensated& a, const Compensated& b) {
  const double diff = (a.s - b.s) + (a.c - b.c);
  return std::abs(diff) <= 0x1p-50 * std::abs(b.s);
}

template <typename T>
bool Computer<T>::Pass1Levels() {
  if constexpr (!std::is_same_v<T, float>) {
    return false;  // renders are float
  } else {
    const internal::LevelFrame& f = *frame_;
    const size_t levels = f.level_value.size();
    int64_t total = 0;
    for (size_t k = 0; k < levels; ++k) {
      if (f.level_count[k] == 0) continue;
      const float x = f.level_value[k];
      if (!(x >= 0.0f && x <= 1.0f)) return false;  // also NaN
      total += f.level_count[k];
    }
    if (total != int64_t(n_)) return false;
    // The mean the levels give: almost always the mean of the sum in pass
    // 1's order (the same to about 2^-100 relative), so that pass 2's
    // moments about it come in the same pass, to be kept if it is (Run).
    const Compensated exact = LevelSum(f, [](double x) { return x; });
    levels_mean_ = MeanOf(exact, total);
    sum_.assign(chunks_, {});
    m2_.assign(chunks_, {});
    m3_.assign(chunks_, {});
    m4_.assign(chunks_, {});
    ForChunks(0, chunks_, [&](size_t c) {
      internal::StatLanes lanes;
      internal::StatPass2 p;
      if (avx512_) {
        internal::StatsSumAndMomentsAvx512(v_ + Begin(c), Size(c), levels_mean_,
                                           &lanes, &p);
      } else {
        internal::StatsSumAndMomentsScalar(v_ + Begin(c), Size(c), levels_mean_,
                                           &lanes, &p);
      }
      sum_[c] = Fold(lanes);
      m2_[c] = Fold(p.m2);
      m3_[c] = Fold(p.m3);
      m4_[c] = Fold(p.m4);
    });
    Compensated sum;
    for (const Compensated& c : sum_) sum.Add(c);
    // Values that are not those of the levels (a NaN among them too).
    if (!Agree(sum, exact)) return false;
    // What pass 1 counts, per level.
    for (size_t k = 0; k < levels; ++k) {
      const int64_t c = f.level_count[k];
      if (c == 0) continue;
      const double x = double(f.level_value[k]);
      histogram_[size_t(Level(x))] += c;
      if (x <= black_level_) black_ += c;
    }
    count_ = total;
    in_mask_ = total;
    return true;
  }
}

// The second moment of pass 2 against the levels': the same terms
// (d = v - mean, d^2), summed in another order.
template <typename T>
bool Computer<T>::MomentsAgreeWithLevels(double mean) const {
  Compensated m2;
  for (const Compensated& c : m2_) m2.Add(c);
  return Agree(m2, LevelSum(*frame_, [mean](double x) {
                 const double d = x - mean;
                 return d * d;
               }));
}

template <typename T>
void Computer<T>::LevelBins(const internal::StatTargets& targets) {
  const internal::LevelFrame& f = *frame_;
  for (size_t k = 0; k < f.level_value.size(); ++k) {
    if (f.level_count[k] == 0) continue;
    const double x = double(f.level_value[k]) + 0.0;  // +0 for -0
    const int level = Level(x);
    for (int t = 0; t < 8; ++t) {
      if (targets.levels[t] == level) {
        level_bins_[size_t(t)].emplace_back(x, f.level_count[k]);
        break;
      }
    }
  }
  for (auto& bin : level_bins_) std::sort(bin.begin(), bin.end());
}

// The r-th smallest value of selection bin `slot` (r < its count; the
// bins sorted by LevelBins).
template <typename T>
double Computer<T>::SelectLevel(int slot, int64_t r) const {
  const auto& bin = level_bins_[size_t(slot)];
  for (const auto& [value, c] : bin) {
    if (r < c) return value;
    r -= c;
  }
  return bin.back().first;  // not reached for a valid r
}

template <typename T>
void Computer<T>::Pass1() {
  sum_.assign(chunks_, {});
  for (size_t b0 = 0; b0 < chunks_; b0 += kBatch / kChunk) {
    const size_t b1 = std::min(chunks_, b0 + kBatch / kChunk);
    tbb::enumerable_thread_specific<internal::StatPass1> locals;
    ForChunks(b0, b1, [&](size_t c) {
      internal::StatPass1& l = locals.local();
      l.sum = {};
      if (avx512_) {
        internal::StatsPass1Avx512(v_ + Begin(c), MaskAt(c), Size(c),
                                   black_level_, &l);
      } else {
        internal::StatsPass1Scalar(v_ + Begin(c), MaskAt(c), Size(c),
                                   black_level_, &l);
      }
      sum_[c] = Fold(l.sum);
    });
    for (const internal::StatPass1& l : locals) {
      for (int k = 0; k < 256; ++k) {
        for (int h = 0; h < internal::kStatHistograms; ++h) {
          histogram_[k] += l.hist[h][k];
        }
      }
      count_ += l.count;
      black_ += l.black;
      in_mask_ += l.in_mask;
    }
  }
}

template <typename T>
void Computer<T>::Pass2(double mean, const internal::StatTargets& targets) {
  const int32_t* levels = targets.levels;
  m2_.assign(chunks_, {});
  m3_.assign(chunks_, {});
  m4_.assign(chunks_, {});
  struct Local {
    std::vector<double> hits = std::vector<double>(kChunk);
    std::vector<int32_t> hit_levels = std::vector<int32_t>(kChunk);
    std::array<BinValues, 8> bins;
  };
  int8_t slot_of[256];
  std::fill_n(slot_of, 256, int8_t{-1});
  for (int t = 0; t < 8; ++t) {
    if (levels[t] >= 0) slot_of[levels[t]] = int8_t(t);
  }
  tbb::enumerable_thread_specific<Local> locals;
  ForChunks(0, chunks_, [&](size_t c) {
    Local& l = locals.local();
    internal::StatPass2 p;
    size_t n_hits = 0;
    if (avx512_) {
      internal::StatsPass2Avx512(v_ + Begin(c), MaskAt(c), Size(c), mean,
                                 targets, &p, l.hits.data(),
                                 l.hit_levels.data(), &n_hits);
    } else {
      internal::StatsPass2Scalar(v_ + Begin(c), MaskAt(c), Size(c), mean,
                                 targets, &p, l.hits.data(),
                                 l.hit_levels.data(), &n_hits);
    }
    m2_[c] = Fold(p.m2);
    m3_[c] = Fold(p.m3);
    m4_[c] = Fold(p.m4);
    for (size_t h = 0; h < n_hits; ++h) {
      l.bins[size_t(slot_of[l.hit_levels[h]])].Add(l.hits[h]);
    }
  });
  for (const Local& l : locals) {
    for (int t = 0; t < 8; ++t) bins_[t].Merge(l.bins[t]);
  }
}

template <typename T>
ImageStatistics Computer<T>::Run() {
  ImageStatistics st;
  if (frame_ == nullptr) {
    Pass1();
  } else if (!Pass1Levels()) {
    levels_failed_ = true;
    return st;
  }
  const int64_t n = count_;
  const int64_t non_finite = in_mask_ - n;
  if (non_finite > 0) {
    st.notes.push_back(std::to_string(non_finite) +
                       " non-finite values were excluded");
  }
  st.pixels = n;
  if (n == 0) {
    st.notes.push_back("no object pixels: statistics undefined");
    return st;
  }
  st.histogram = histogram_;
  Compensated sum;
  for (const Compensated& c : sum_) sum.Add(c);
  const double nd = double(n);
  const double mean = MeanOf(sum, n);

  // The order statistics of the three percentiles (as PercentileOfSorted):
  // ranks floor(h) and floor(h) + 1, their bins and ranks inside them.
  const double percent[3] = {5, 50, 95};
  double h[3];
  int64_t lo[3];
  std::vector<int64_t> ranks;
  for (int p = 0; p < 3; ++p) {
    h[p] = double(n - 1) * percent[p] / 100.0;
    lo[p] = int64_t(std::floor(h[p]));
    ranks.push_back(lo[p]);
    if (lo[p] + 1 < n) ranks.push_back(lo[p] + 1);
  }
  internal::StatTargets targets;
  int32_t* levels = targets.levels;
  std::vector<int> slot(ranks.size());
  std::vector<int64_t> inner(ranks.size());
  for (size_t r = 0; r < ranks.size(); ++r) {
    int64_t below = 0;
    int k = 0;
    while (below + histogram_[k] <= ranks[r]) below += histogram_[k++];
    inner[r] = ranks[r] - below;
    int t = 0;
    while (levels[t] >= 0 && levels[t] != k) ++t;
    levels[t] = k;
    slot[r] = t;
  }

  SetIntervals(&targets);
  if (frame_ == nullptr) {
    Pass2(mean, targets);
  } else {
    // The moments only, if pass 1 did not give them about this mean: the
    // bins' values come from the levels.
    if (std::bit_cast<uint64_t>(mean) !=
        std::bit_cast<uint64_t>(levels_mean_)) {
      Pass2(mean, internal::StatTargets{});
    }
    if (!MomentsAgreeWithLevels(mean)) {
      levels_failed_ = true;
      return st;
    }
    LevelBins(targets);
  }

  std::vector<double> order(ranks.size());
  for (size_t r = 0; r < ranks.size(); ++r) {
    order[r] = frame_ ? SelectLevel(slot[r], inner[r])
                      : bins_[slot[r]].Select(inner[r]);
  }
  auto at = [&](int64_t rank) {
    return order[std::find(ranks.begin(), ranks.end(), rank) - ranks.begin()];
  };
  double pct[3];
  for (int p = 0; p < 3; ++p) {
    const double a = at(lo[p]);
    pct[p] = lo[p] + 1 >= n ? a : a + (h[p] - lo[p]) * (at(lo[p] + 1) - a);
  }

  Compensated s2, s3, s4;
  for (size_t c = 0; c < chunks_; ++c) {
    s2.Add(m2_[c]);
    s3.Add(m3_[c]);
    s4.Add(m4_[c]);
  }
  const double m2 = s2.Value() / nd, m3 = s3.Value() / nd, m4 = s4.Value() / nd;
  st.mean = mean;
  st.sd = std::sqrt(m2);
  st.blackshot = double(black_) / nd;
  st.p5 = pct[0];
  st.p50 = pct[1];
  st.p95 = pct[2];
  if (*st.p50 > 0) {
    st.contrast = (*st.p95 - *st.p5) / (2.0 * *st.p50);
  } else {
    st.notes.push_back("contrast undefined: the median p50 is 0");
  }
  if (m2 > 0 && n >= 4) {
    const double g1 = m3 / std::pow(m2, 1.5);
    const double g2 = m4 / (m2 * m2) - 3.0;
    st.skewness = g1;
    st.kurtosis = g2;
    const double G1 = g1 * std::sqrt(nd * (nd - 1)) / (nd - 2);
    const double G2 = (nd - 1) / ((nd - 2) * (nd - 3)) * ((nd + 1) * g2 + 6.0);
    const double denom = G2 + 3.0 * (nd - 1) * (nd - 1) / ((nd - 2) * (nd - 3));
    if (denom > 0) st.bimodality = (G1 * G1 + 1.0) / denom;
  } else {
    st.notes.push_back(
        "skewness, kurtosis and bimodality undefined: zero variance or fewer "
        "than 4 pixels");
  }
  return st;
}

template <typename T>
ImageStatistics Compute(std::span<const T> values,
                        std::span<const uint8_t> mask,
                        const StatisticsOptions& options) {
  ::relief::ScopedStage stage("statistics");
  Computer<T> computer(values.data(), values.size(),
                       mask.empty() ? nullptr : mask.data(), mask.size(),
                       options);
  ImageStatistics st = computer.Run();
  st.black_level = options.black_level;
  return st;
}

}  // namespace

ImageStatistics ComputeStatistics(std::span<const double> values,
                                  std::span<const uint8_t> mask,
                                  const StatisticsOptions& options) {
  return Compute(values, mask, options);
}

ImageStatistics ComputeStatistics(std::span<const float> values,
                                  std::span<const uint8_t> mask,
                                  const StatisticsOptions& options) {
  return Compute(values, mask, options);
}

ImageStatistics ComputeStatistics(const std::vector<double>& values,
                                  const std::vector<uint8_t>& mask,
                                  const StatisticsOptions& options) {
  return Compute(std::span<const double>(values),
                 std::span<const uint8_t>(mask), options);
}

ImageStatistics ComputeStatistics(const std::vector<float>& values,
                                  const std::vector<uint8_t>& mask,
                                  const StatisticsOptions& options) {
  return Compute(std::span<const float>(values), std::span<const uint8_t>(mask),
                 options);
}

namespace internal {

std::optional<ImageStatistics> LevelStatistics(
    const LevelFrame& frame, const StatisticsOptions& options) {
  const size_t n = frame.values.size();
  const size_t levels = frame.level_value.size();
  if (n == 0 || frame.level_count.size() != levels) return std::nullopt;
  ::relief::ScopedStage stage("statistics");
  Computer<float> computer(frame.values.data(), n, nullptr, 0, options);
  computer.SetFrame(&frame);
  ImageStatistics st = computer.Run();
  if (computer.levels_failed()) return std::nullopt;
  st.black_level = options.black_level;
  return st;
}

}  // namespace internal

std::string FormatStatistic(const std::optional<double>& value) {
  if (!value || !std::isfinite(*value)) return "n/a";
  return FormatFull(*value);
}

}  // namespace relief::stimuli
