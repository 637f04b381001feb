// Statistics of SPEC §1 against hand values and against numpy (an
// independent implementation, run here when Debian's python3-numpy is
// installed, as scripts/setup.sh does).
#include "relief/stimuli/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "relief/stimuli/random_field.h"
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

}  // namespace
}  // namespace relief::stimuli
