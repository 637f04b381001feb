// The image statistics against hand values, against numpy (an independent
// implementation, run here when Debian's python3-numpy is installed, as
// scripts/setup.sh does), against the sorting implementation they replaced
// (tests/stimuli/statistics_reference.h) bit for bit on renders and
// awkward data, against a 113-bit reference, and across instruction sets
// and thread counts; the statistics of renders from levels against those
// of their values, bit for bit.
#include "relief/stimuli/statistics.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "relief/stimuli/random_field.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"
#include "stimuli/internal/kernels.h"
#include "stimuli/internal/level_statistics.h"
#include "stimuli/internal/level_values.h"
#include "tests/stimuli/statistics_reference.h"
#include "tests/stimuli/test_util.h"

namespace relief::stimuli {
namespace {

TEST(StatisticsTest, HandValues) {
  const std::vector<double> v = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5,
                                 0.6, 0.7, 0.8, 0.9, 1.0};
  const ImageStatistics st = ComputeStatistics(v, {}, {});
  EXPECT_EQ(st.pixels, 11);
  EXPECT_DOUBLE_EQ(*st.mean, 0.5);
  EXPECT_DOUBLE_EQ(*st.p50, 0.5);
  EXPECT_DOUBLE_EQ(*st.p5, 0.05);  // h = 0.5 between 0.0 and 0.1
  EXPECT_DOUBLE_EQ(*st.p95, 0.95);
  EXPECT_DOUBLE_EQ(*st.contrast, 0.9 / 1.0);
  EXPECT_DOUBLE_EQ(*st.blackshot, 1.0 / 11);
  EXPECT_NEAR(*st.sd, std::sqrt(0.1), 1e-15);  // population sd
  EXPECT_EQ(st.histogram[0], 1);
  EXPECT_EQ(st.histogram[255], 1);
  EXPECT_EQ(st.histogram[std::lround(0.5 * 255)], 1);
}

TEST(StatisticsTest, MaskSelectsObjectPixels) {
  const std::vector<float> v = {0.9f, 0.1f, 0.5f, 0.7f};
  const std::vector<uint8_t> mask = {0, 1, 1, 0};
  const ImageStatistics st = ComputeStatistics(v, mask, {});
  EXPECT_EQ(st.pixels, 2);
  EXPECT_NEAR(*st.mean, 0.3, 1e-7);
}

TEST(StatisticsTest, UndefinedValuesAreNullNotNaN) {
  const ImageStatistics zero =
      ComputeStatistics(std::vector<double>(10, 0.0), {}, {});
  EXPECT_FALSE(zero.contrast);
  EXPECT_EQ(FormatStatistic(zero.contrast), "n/a");
  EXPECT_FALSE(zero.notes.empty());
  EXPECT_EQ(*zero.blackshot, 1.0);
  EXPECT_FALSE(zero.bimodality);
  const ImageStatistics none = ComputeStatistics(std::vector<double>{}, {}, {});
  EXPECT_EQ(none.pixels, 0);
  EXPECT_FALSE(none.mean);
  const ImageStatistics nan =
      ComputeStatistics(std::vector<double>{0.5, std::nan(""), 0.25}, {}, {});
  EXPECT_EQ(nan.pixels, 2);
}

TEST(StatisticsTest, BimodalityCoefficient) {
  // Two separated modes: b well above 5/9; a Gaussian: about 1/3.
  std::vector<double> two, one;
  SplitMix64 rng(5);
  for (int i = 0; i < 20000; ++i) {
    two.push_back((i % 2 ? 0.2 : 0.8) + 0.02 * rng.Normal());
    one.push_back(0.5 + 0.1 * rng.Normal());
  }
  EXPECT_GT(*ComputeStatistics(two, {}, {}).bimodality, 0.85);
  EXPECT_NEAR(*ComputeStatistics(one, {}, {}).bimodality, 1.0 / 3, 0.02);
}

TEST(StatisticsTest, FormatRoundTrips) {
  const double x = 0.1 + 0.2;
  EXPECT_EQ(std::stod(FormatStatistic(x)), x);
  EXPECT_EQ(FormatStatistic(std::nullopt), "n/a");
}

// numpy's percentile (linear), mean, std (ddof 0) on 10,000 values with
// ties and a mask: agreement to 1e-12.
TEST(StatisticsTest, AgreesWithNumpy) {
  if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") != 0) {
    GTEST_SKIP()
        << "python3-numpy not installed (scripts/setup.sh installs it)";
  }
  relief::testing::TempDir dir;
  std::vector<double> v;
  std::vector<uint8_t> mask;
  SplitMix64 rng(9);
  {
    std::ofstream out(dir.File("values.txt"));
    out.precision(17);
    for (int i = 0; i < 10000; ++i) {
      double x = std::clamp(0.45 + 0.2 * rng.Normal(), 0.0, 1.0);
      if (i % 5 == 0) x = std::round(x * 255) / 255;  // ties
      v.push_back(x);
      mask.push_back(i % 7 != 0);
      out << x << " " << int(mask.back()) << "\n";
    }
  }
  const std::string script = dir.File("ref.py");
  {
    std::ofstream py(script);
    py << "import numpy as np, sys\n"
          "a = np.loadtxt(sys.argv[1])\n"
          "x = a[a[:, 1] == 1, 0]\n"
          "p5, p50, p95 = np.percentile(x, [5, 50, 95])\n"
          "print('%.17g %.17g %.17g %.17g %.17g %.17g %.17g' % (x.mean(), "
          "x.std(), p5, p50, p95, (p95 - p5) / (2 * p50), "
          "np.mean(x <= 2 / 255)))\n";
  }
  const std::string out = dir.File("ref.txt");
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script + " " +
                         dir.File("values.txt") + " > " + out)
                            .c_str()),
            0);
  std::ifstream in(out);
  double mean, sd, p5, p50, p95, contrast, black;
  in >> mean >> sd >> p5 >> p50 >> p95 >> contrast >> black;
  const ImageStatistics st = ComputeStatistics(v, mask, {});
  EXPECT_NEAR(*st.mean, mean, 1e-12);
  EXPECT_NEAR(*st.sd, sd, 1e-12);
  EXPECT_NEAR(*st.p5, p5, 1e-12);
  EXPECT_NEAR(*st.p50, p50, 1e-12);
  EXPECT_NEAR(*st.p95, p95, 1e-12);
  EXPECT_NEAR(*st.contrast, contrast, 1e-12);
  EXPECT_NEAR(*st.blackshot, black, 1e-12);
}

// Equal, or both undefined. NaN never occurs (the statistics never produce
// it); == also treats -0 and +0 as equal, which the selection returns as +0
// where a sort may place either.
bool Same(const std::optional<double>& a, const std::optional<double>& b) {
  return a.has_value() == b.has_value() && (!a || *a == *b);
}

bool Near(const std::optional<double>& a, const std::optional<double>& b,
          double rel) {
  if (a.has_value() != b.has_value()) return false;
  if (!a) return true;
  return std::abs(*a - *b) <= rel * std::max(std::abs(*b), 1e-300);
}

// Exact for the order statistics and everything counted; mean and sd to
// 1e-12 relative (compensated double sums against long double ones: both
// within about 1e-16 of the exact value here, so almost always the same
// double); skewness, kurtosis and bimodality to 1e-9 (plain sums of the
// third and fourth powers, a cancelling sum for the skewness).
struct Tally {
  int cases = 0, mean_same = 0, sd_same = 0;
};
template <typename T>
void ExpectAsSorting(const std::vector<T>& v, const std::vector<uint8_t>& mask,
                     const std::string& what, Tally* tally = nullptr) {
  const StatisticsOptions options;
  const ImageStatistics got = ComputeStatistics(v, mask, options);
  const ImageStatistics want =
      relief::testing::SortingStatistics(v, mask, options);
  EXPECT_EQ(got.pixels, want.pixels) << what;
  EXPECT_TRUE(Same(got.p5, want.p5)) << what;
  EXPECT_TRUE(Same(got.p50, want.p50)) << what;
  EXPECT_TRUE(Same(got.p95, want.p95)) << what;
  EXPECT_TRUE(Same(got.contrast, want.contrast)) << what;
  EXPECT_TRUE(Same(got.blackshot, want.blackshot)) << what;
  EXPECT_EQ(got.histogram, want.histogram) << what;
  EXPECT_EQ(got.notes, want.notes) << what;
  EXPECT_TRUE(Near(got.mean, want.mean, 1e-12))
      << what << ": " << got.mean.value_or(-1) << " " << want.mean.value_or(-1);
  EXPECT_TRUE(Near(got.sd, want.sd, 1e-12)) << what;
  EXPECT_TRUE(Near(got.skewness, want.skewness, 1e-9)) << what;
  EXPECT_TRUE(Near(got.kurtosis, want.kurtosis, 1e-9)) << what;
  EXPECT_TRUE(Near(got.bimodality, want.bimodality, 1e-9)) << what;
  if (tally) {
    ++tally->cases;
    tally->mean_same += Same(got.mean, want.mean);
    tally->sd_same += Same(got.sd, want.sd);
  }
}

// The built-in textures (their 256 x 256 corners, to keep the test short)
// rendered in every mode at several angles (the plane contract, and a
// masked sphere): the statistics relief publishes, as the sorting
// implementation computed them.
TEST(StatisticsSelectionTest, RendersAsBeforeBitForBit) {
  Tally tally;
  Renderer renderer;
  for (const char* name :
       {"builtin:plaster", "builtin:gaussian-low", "builtin:gaussian-high"}) {
    std::string error;
    const TexturePtr full = LoadTexture(name, {}, &error);
    ASSERT_TRUE(full) << error;
    std::vector<double> corner(256 * 256);
    for (int y = 0; y < 256; ++y) {
      for (int x = 0; x < 256; ++x) {
        corner[size_t(y) * 256 + x] =
            full->gray()[size_t(y) * full->width() + x];
      }
    }
    const TexturePtr texture =
        Texture::FromGray(name, 256, 256, corner, full->format(), &error);
    ASSERT_TRUE(texture) << error;
    for (Mode mode :
         {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
      for (double theta : {0.0, 40.0, 80.0}) {
        for (ObjectKind object : {ObjectKind::kPlane, ObjectKind::kSphere}) {
          RenderOptions o;
          o.scene.object = object;
          o.scene.theta_deg = theta;
          o.shading.mode = mode;
          if (object == ObjectKind::kSphere) {
            o.scene.width = o.scene.height = 96;
          }
          RenderResult r;
          ASSERT_TRUE(renderer.Render(texture, o, &r, &error)) << error;
          ExpectAsSorting(r.Gray(), r.mask(),
                          std::string(name) + " " +
                              std::string(ModeName(mode)) + " " +
                              std::to_string(theta),
                          &tally);
        }
      }
    }
  }
  // The compensated mean and sd equal the long double ones on most renders.
  std::printf("mean identical in %d of %d renders, sd in %d\n", tally.mean_same,
              tally.cases, tally.sd_same);
  EXPECT_GE(tally.mean_same * 10, tally.cases * 9);
}

TEST(StatisticsSelectionTest, AwkwardDataAsBeforeBitForBit) {
  SplitMix64 rng(21);
  // Ties: few distinct 8-bit levels, many repeats; across several chunks
  // (the parallel path) and with a mask.
  {
    std::vector<float> v(70001);
    std::vector<uint8_t> mask(v.size());
    for (size_t i = 0; i < v.size(); ++i) {
      v[i] = float(int(rng.Uniform() * 5) * 51) / 255.0f;
      mask[i] = rng.Uniform() < 0.8;
    }
    ExpectAsSorting(v, mask, "ties");
    ExpectAsSorting(v, {}, "ties, no mask");
  }
  // Constant images, float and double, at 0, 1/3 and 1.
  for (double c : {0.0, 1.0 / 3.0, 1.0}) {
    ExpectAsSorting(std::vector<float>(40000, float(c)), {}, "constant float");
    if (c != 1.0 / 3.0) {
      ExpectAsSorting(std::vector<double>(40000, c), {}, "constant double");
    }
  }
  // The one known difference: 40,000 copies of the double 1/3 sum to a
  // long double that, divided by n, is not 1/3 again, so the sorting
  // implementation reported a spurious sd of about 1e-17 and skewness
  // and kurtosis of rounding noise; the compensated mean is 1/3 exactly,
  // sd 0, the moments undefined (noted).
  {
    const std::vector<double> third(40000, 1.0 / 3.0);
    const ImageStatistics got = ComputeStatistics(third, {}, {});
    const ImageStatistics old =
        relief::testing::SortingStatistics(third, {}, {});
    EXPECT_EQ(*got.mean, 1.0 / 3.0);
    EXPECT_EQ(*got.sd, 0.0);
    EXPECT_FALSE(got.skewness);
    EXPECT_LT(*old.sd, 1e-15);
    EXPECT_EQ(*got.p50, *old.p50);
  }
  // Tiny masks: 0 to 5 pixels, of an image of continuous values.
  {
    std::vector<double> v(1000);
    for (double& x : v) x = rng.Uniform();
    for (int k = 0; k <= 5; ++k) {
      std::vector<uint8_t> mask(v.size(), 0);
      for (int j = 0; j < k; ++j) mask[size_t(j) * 97 + 3] = 1;
      ExpectAsSorting(v, mask, "tiny mask " + std::to_string(k));
    }
    // A mask shorter than the values: those past its end are outside.
    ExpectAsSorting(v, std::vector<uint8_t>(333, 1), "short mask");
  }
  // 16-bit data (k / 65535) and full-precision float and double data, with
  // values outside [0, 1] (float images may hold them), -0, and
  // non-finite values to exclude; sizes that are not a multiple of the
  // 32-value blocks.
  {
    std::vector<double> sixteen(50003), d(33337);
    std::vector<float> f(33339);
    for (double& x : sixteen) x = std::floor(rng.Uniform() * 65536) / 65535;
    for (double& x : d) x = 1.4 * rng.Uniform() - 0.2;
    for (float& x : f) x = float(0.5 + 0.3 * rng.Normal());
    d[5] = -0.0;
    d[6] = std::numeric_limits<double>::infinity();
    d[7] = std::nan("");
    f[8] = -std::numeric_limits<float>::infinity();
    f[9] = std::nanf("");
    f[10] = -0.0f;
    ExpectAsSorting(sixteen, {}, "16-bit");
    ExpectAsSorting(d, {}, "double");
    ExpectAsSorting(f, {}, "float");
    // Values straddling one 8-bit level's rounding boundary exactly.
    std::vector<double> edge;
    for (int k = 0; k < 600; ++k) {
      const double b = (100 + 0.5) / 255.0;
      edge.push_back(std::nextafter(b, k % 2 ? 2.0 : -2.0));
      edge.push_back(b);
    }
    ExpectAsSorting(edge, {}, "level edge");
  }
}

// Mean and variance against a 113-bit (__float128) two-pass reference, on
// data that defeats naive sums: a large offset with small spread, 2^18
// values.
TEST(StatisticsSelectionTest, MeanAndSdAgainstQuadPrecision) {
  SplitMix64 rng(4);
  for (const double spread : {0.2, 1e-6}) {
    std::vector<double> v(1 << 18);
    for (double& x : v) x = 0.7 + spread * rng.Normal();
    __float128 sum = 0;
    for (double x : v) sum += x;
    const __float128 mean = sum / v.size();
    __float128 m2 = 0;
    for (double x : v) m2 += (x - mean) * (x - mean);
    const double var = double(m2 / v.size());
    const ImageStatistics st = ComputeStatistics(v, {}, {});
    EXPECT_LE(std::abs(*st.mean - double(mean)),
              2 * std::numeric_limits<double>::epsilon() * double(mean))
        << spread;
    EXPECT_LE(std::abs(*st.sd * *st.sd - var), 1e-14 * var) << spread;
  }
}

// The same bits whatever the instruction set and the number of threads.
TEST(StatisticsSelectionTest, SameBitsAcrossIsasAndThreads) {
  SplitMix64 rng(8);
  // 19 chunks of 16,384: enough for the passes to go parallel.
  std::vector<float> v(300007);
  std::vector<uint8_t> mask(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    v[i] = float(std::clamp(0.4 + 0.25 * rng.Normal(), -0.1, 1.1));
    mask[i] = i % 13 != 0;
  }
  auto run = [&] { return ComputeStatistics(v, mask, {}); };
  auto bits = [](const ImageStatistics& s) {
    std::vector<double> out;
    for (const auto& x : {s.mean, s.sd, s.p5, s.p50, s.p95, s.contrast,
                          s.blackshot, s.skewness, s.kurtosis, s.bimodality}) {
      out.push_back(x.value_or(-1));
    }
    return out;
  };
  const auto all = bits(run());
  tbb::task_arena one(1);
  std::vector<double> single;
  one.execute([&] { single = bits(run()); });
  EXPECT_EQ(std::memcmp(all.data(), single.data(), all.size() * 8), 0);
  for (internal::Isa isa :
       {internal::Isa::kScalar, internal::Isa::kAvx2, internal::Isa::kAvx512}) {
    internal::SetActiveIsa(isa);
    const auto got = bits(run());
    EXPECT_EQ(std::memcmp(all.data(), got.data(), all.size() * 8), 0)
        << internal::IsaName(isa);
  }
  internal::SetActiveIsa(internal::Isa::kAvx512);
}

// Every field, bit for bit (histogram and notes too).
void ExpectSameBits(const ImageStatistics& got, const ImageStatistics& want,
                    const std::string& what) {
  auto bits = [](const ImageStatistics& s) {
    std::vector<double> out;
    for (const auto& x : {s.mean, s.sd, s.p5, s.p50, s.p95, s.contrast,
                          s.blackshot, s.skewness, s.kurtosis, s.bimodality}) {
      out.push_back(x.has_value() ? *x : -1e300);
    }
    return out;
  };
  const std::vector<double> a = bits(got), b = bits(want);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0)
      << what;
  EXPECT_EQ(got.pixels, want.pixels) << what;
  EXPECT_EQ(got.histogram, want.histogram) << what;
  EXPECT_EQ(got.notes, want.notes) << what;
  EXPECT_EQ(got.black_level, want.black_level) << what;
}

// A w x h texture of 8- or 16-bit levels: smooth structure plus grain, or
// (few = true) three levels only, for ties in every percentile's bin.
TexturePtr LevelTexture(int w, int h, int bits, bool few) {
  const double top = bits == 8 ? 255.0 : 65535.0;
  const std::vector<double> field = PeriodicGaussianField(w, h, 4.0, 21);
  SplitMix64 rng(22);
  std::vector<uint8_t> l8(size_t(w) * h);
  std::vector<uint16_t> l16(size_t(w) * h);
  for (size_t i = 0; i < l8.size(); ++i) {
    const double z = field[i] + 0.3 * rng.Normal();
    double v = 1.0 / (1.0 + std::exp(-z));
    if (few) v = v < 0.4 ? 0.1 : v < 0.6 ? 0.5 : 0.9;
    const uint32_t k = uint32_t(std::lround(top * v));
    l8[i] = uint8_t(std::min<uint32_t>(k, 255));
    l16[i] = uint16_t(k);
  }
  std::string error;
  TexturePtr t = bits == 8 ? Texture::FromLevels("levels", w, h, l8, &error)
                           : Texture::FromLevels("levels", w, h, l16, &error);
  EXPECT_TRUE(t) << error;
  return t;
}

// A render of the plane contract from a texture with levels brings the
// levels' values and counts (RenderResult::level_values) where every pixel
// went through the vector kernels whole; its statistics, counted from the
// levels, are those of its pixels bit for bit: every mode, 8 and 16 bits,
// ties, texels shifted by an offset, dark renders, three black levels, every
// instruction set, widths with and without a scalar tail.
TEST(LevelStatisticsTest, RendersFromLevelsGiveTheStatisticsOfTheirPixels) {
  int counted_from_levels = 0, cases = 0;
  for (internal::Isa isa :
       {internal::Isa::kScalar, internal::Isa::kAvx2, internal::Isa::kAvx512}) {
    internal::SetActiveIsa(isa);
    const internal::Isa active = internal::ActiveIsa();
    for (int bits : {8, 16}) {
      for (bool few : {false, true}) {
        for (const auto& [w, h] : {std::pair{96, 64}, std::pair{97, 61}}) {
          const TexturePtr texture = LevelTexture(w, h, bits, few);
          for (Mode mode :
               {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D}) {
            for (double theta : {40.0, 75.0, 100.0}) {
              for (double offset : {0.0, 13.0}) {
                RenderOptions o;
                o.shading.mode = mode;
                o.shading.s = 0.2;
                o.shading.roughness = 0.4;
                o.scene.theta_deg = theta;
                o.scene.offset_x = offset;
                o.scene.offset_y = offset;
                Renderer renderer;
                RenderResult r;
                std::string error;
                ASSERT_TRUE(renderer.Render(texture, o, &r, &error)) << error;
                const std::string what =
                    std::string(internal::IsaName(active)) + ", " +
                    std::to_string(bits) + " bits, " + (few ? "few, " : "") +
                    std::to_string(w) + " wide, " +
                    std::string(ModeName(mode)) + ", theta " +
                    std::to_string(theta) + ", offset " +
                    std::to_string(offset);
                const bool whole = w % int(internal::KernelWidth(active)) == 0;
                EXPECT_EQ(r.level_values != nullptr, whole) << what;
                if (whole) {
                  // The promise itself: each pixel its level's value (the
                  // texels shifted by the offset, one way or the other).
                  const std::vector<float>& value = r.level_values->values();
                  int64_t wrong[2] = {0, 0};
                  for (int sign : {0, 1}) {
                    const int dx = sign ? w - int(offset) : int(offset);
                    const int dy = sign ? h - int(offset) : int(offset);
                    for (int y = 0; y < h; ++y) {
                      for (int x = 0; x < w; ++x) {
                        const size_t t =
                            size_t((y + dy) % h) * w + size_t((x + dx) % w);
                        const uint32_t k = bits == 8 ? texture->levels8()[t]
                                                     : texture->levels16()[t];
                        wrong[sign] +=
                            std::memcmp(&value[k], &r.pixels[size_t(y) * w + x],
                                        sizeof(float)) != 0;
                      }
                    }
                  }
                  EXPECT_EQ(std::min(wrong[0], wrong[1]), 0) << what;
                }
                // The last: a pixel's own value, which it is at or below.
                for (double black : {2.0 / 255.0, 0.5, double(r.pixels[7])}) {
                  StatisticsOptions so;
                  so.black_level = black;
                  const ImageStatistics want = ComputeStatistics(
                      std::span<const float>(r.pixels), {}, so);
                  ExpectSameBits(GrayStatistics(r, so), want,
                                 what + ", black " + std::to_string(black));
                  if (whole) {
                    internal::LevelFrame frame{r.pixels,
                                               r.level_values->values(),
                                               r.level_values->counts()};
                    const auto got = internal::LevelStatistics(frame, so);
                    ASSERT_TRUE(got.has_value()) << what;
                    ExpectSameBits(*got, want, what + " (from levels)");
                    ++counted_from_levels;
                  }
                  ++cases;
                }
              }
            }
          }
        }
      }
    }
  }
  internal::SetActiveIsa(internal::Isa::kAvx512);
  std::printf("%d of %d statistics counted from levels\n", counted_from_levels,
              cases);
  EXPECT_GT(counted_from_levels, 0);
}

// Pixels changed after the render are found (their sum or second moment
// disagrees with the levels'), and the statistics are those of the pixels
// as they are: a pixel one gray level up, a dark pixel a little up, a NaN,
// an infinity, a pixel set to another level's value. Pixels moved (the same
// values elsewhere) change no statistic and may be counted from the levels.
TEST(LevelStatisticsTest, ChangedPixelsAreFoundAndCountedFromThemselves) {
  const TexturePtr texture = LevelTexture(128, 96, 8, false);
  RenderOptions o;
  o.scene.theta_deg = 40;
  Renderer renderer;
  RenderResult base;
  std::string error;
  ASSERT_TRUE(renderer.Render(texture, o, &base, &error)) << error;
  ASSERT_TRUE(base.level_values);
  const std::vector<float>& value = base.level_values->values();
  size_t dark = 0, other = 0;
  for (size_t i = 0; i < base.pixels.size(); ++i) {
    if (base.pixels[i] < base.pixels[dark]) dark = i;
    if (base.pixels[i] != base.pixels[0]) other = i;
  }
  struct Change {
    const char* what;
    std::function<void(std::vector<float>*)> apply;
    bool found;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<Change> changes = {
      {"one gray level up",
       [](std::vector<float>* p) { (*p)[777] += 1.0f / 255.0f; }, true},
      {"the darkest pixel 1e-4 up",
       [&](std::vector<float>* p) { (*p)[dark] += 1e-4f; }, true},
      {"a NaN", [&](std::vector<float>* p) { (*p)[5] = nan; }, true},
      {"an infinity", [&](std::vector<float>* p) { (*p)[6] = inf; }, true},
      {"another level's value",
       [&](std::vector<float>* p) { (*p)[7] = value[200]; }, true},
      {"two pixels swapped",
       [&](std::vector<float>* p) { std::swap((*p)[0], (*p)[other]); }, false},
  };
  for (const Change& c : changes) {
    RenderResult r = base;
    c.apply(&r.pixels);
    const ImageStatistics want =
        ComputeStatistics(std::span<const float>(r.pixels), {}, {});
    ExpectSameBits(GrayStatistics(r, {}), want, c.what);
    internal::LevelFrame frame{r.pixels, r.level_values->values(),
                               r.level_values->counts()};
    EXPECT_EQ(!internal::LevelStatistics(frame, {}).has_value(), c.found)
        << c.what;
  }
}

// The moments of the one pass are about the levels' exact mean; where the
// mean of the sum in pass 1's order is another double, they are taken
// again about that one. Here each row sum of pass 1 ((1 + t) + 1) + t,
// t = 3 2^-54, rounds to 2: the sum loses every t, and its mean is 0.5
// where the exact mean rounds to 0.5 + 2^-53.
TEST(LevelStatisticsTest, WhereTheSumsMeanIsAnotherTheMomentsAreTakenAgain) {
  const float t = std::ldexp(3.0f, -54);
  std::vector<float> v(4096);
  for (size_t i = 0; i < v.size(); ++i) v[i] = (i / 8) % 2 == 0 ? 1.0f : t;
  std::vector<float> level_value(256, 0.0f);
  std::vector<int64_t> level_count(256, 0);
  level_value[0] = 1.0f;
  level_value[1] = t;
  level_count[0] = level_count[1] = int64_t(v.size() / 2);
  const ImageStatistics want =
      ComputeStatistics(std::span<const float>(v), {}, {});
  ASSERT_EQ(*want.mean, 0.5);
  // The exact mean, 0.5 + 1.5 2^-54 (exact in long double), is nearer
  // 0.5 + 2^-53.
  ASSERT_EQ(double(0.5L + 0.5L * t), 0.5 + std::ldexp(1.0, -53));
  for (internal::Isa isa : {internal::Isa::kScalar, internal::Isa::kAvx512}) {
    internal::SetActiveIsa(isa);
    const auto got = internal::LevelStatistics(
        internal::LevelFrame{v, level_value, level_count}, {});
    ASSERT_TRUE(got.has_value()) << internal::IsaName(isa);
    ExpectSameBits(*got, want, internal::IsaName(isa));
  }
  internal::SetActiveIsa(internal::Isa::kAvx512);
}

// Random frames of random level values, including 0, -0, 1, subnormals
// and values on the histogram's bin edges, each level's pixels in random
// places: the same bits as the statistics of the values, on every
// instruction set, where the sums agree (the rest falls back, as it may).
TEST(LevelStatisticsTest, RandomFramesAsTheirValues) {
  SplitMix64 rng(31);
  int from_levels = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const size_t levels = trial % 4 == 0 ? 65536 : 256;
    std::vector<float> level_value(levels);
    for (size_t k = 0; k < levels; ++k) {
      const uint64_t kind = rng.Next() % 8;
      const double u = double(rng.Next() >> 11) * 0x1p-53;
      level_value[k] = kind == 0   ? 0.0f
                       : kind == 1 ? -0.0f
                       : kind == 2 ? 1.0f
                       : kind == 3 ? std::ldexp(float(u), -130)  // subnormal
                       : kind == 4 ? float((std::floor(255 * u) + 0.5) / 255)
                                   : float(u);
    }
    // Some past 8 chunks of 16,384, which the passes take in parallel.
    const size_t n = 1 + rng.Next() % (trial % 5 == 0 ? 200000 : 40000);
    // A few levels in use, or many.
    const size_t used = 1 + rng.Next() % (trial % 2 ? 6 : 300);
    std::vector<uint32_t> pick(used);
    for (uint32_t& p : pick) p = uint32_t(rng.Next() % levels);
    std::vector<float> v(n);
    std::vector<int64_t> level_count(levels, 0);
    for (size_t i = 0; i < n; ++i) {
      const uint32_t k = pick[rng.Next() % used];
      v[i] = level_value[k];
      ++level_count[k];
    }
    for (const float black : {2.0f / 255.0f, level_value[pick[0]]}) {
      StatisticsOptions so;
      so.black_level = std::clamp(double(black), 0.0, 1.0);
      const ImageStatistics want =
          ComputeStatistics(std::span<const float>(v), {}, so);
      for (internal::Isa isa :
           {internal::Isa::kScalar, internal::Isa::kAvx512}) {
        internal::SetActiveIsa(isa);
        const auto got = internal::LevelStatistics(
            internal::LevelFrame{v, level_value, level_count}, so);
        if (!got) continue;
        ++from_levels;
        ExpectSameBits(
            *got, want,
            "trial " + std::to_string(trial) + ", " + internal::IsaName(isa));
      }
    }
  }
  internal::SetActiveIsa(internal::Isa::kAvx512);
  std::printf("%d of 800 counted from levels\n", from_levels);
  EXPECT_GT(from_levels, 700);
}

// No level values where a pixel is not one texel's level: a sphere, a
// supersampled plane, a texture without levels, a colour texture; and a
// result rendered again by a render without them loses the old ones.
TEST(LevelStatisticsTest, OnlyRendersOfOneTexelPerPixelBringLevelValues) {
  const TexturePtr levels = LevelTexture(64, 64, 8, false);
  std::string error;
  const TexturePtr gray =
      Texture::FromGray("gray", 64, 64, std::vector<double>(64 * 64, 0.5),
                        SampleFormat::kUInt8, &error);
  ASSERT_TRUE(gray) << error;
  std::vector<double> rgb(64 * 64 * 3);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = double(i % 7) / 7.0;
  const TexturePtr color =
      Texture::FromRgb("rgb", 64, 64, rgb, SampleFormat::kUInt8, &error);
  ASSERT_TRUE(color) << error;
  Renderer renderer;
  RenderResult r;
  RenderOptions plane;
  ASSERT_TRUE(renderer.Render(levels, plane, &r, &error)) << error;
  EXPECT_TRUE(r.level_values);
  RenderOptions sphere;
  sphere.scene.object = ObjectKind::kSphere;
  RenderOptions supersampled;
  supersampled.scene.supersample = 2;
  for (const auto& [texture, o] :
       {std::pair{levels, sphere}, std::pair{levels, supersampled},
        std::pair{gray, plane}, std::pair{color, plane}}) {
    ASSERT_TRUE(renderer.Render(levels, plane, &r, &error)) << error;
    ASSERT_TRUE(r.level_values);
    ASSERT_TRUE(renderer.Render(texture, o, &r, &error)) << error;
    EXPECT_FALSE(r.level_values) << texture->name();
  }
}

}  // namespace
}  // namespace relief::stimuli
