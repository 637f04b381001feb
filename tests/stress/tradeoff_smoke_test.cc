// relief_tradeoff end to end on 64 x 64 fields: tradeoff.tsv has every
// method for both surfaces with finite numbers, the fast reference's
// errors are 0 (it equals brute force), the two 2.5D evaluations have the
// same errors, and the plot and the per-angle curves are written.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <unistd.h>

#include "tests/stimuli/test_util.h"

namespace {

namespace fs = std::filesystem;

using relief::testing::ReadTsv;

TEST(TradeoffSmokeTest, TableAndPlotAreComplete) {
  const fs::path dir = fs::temp_directory_path() /
                       ("relief_tradeoff_smoke_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = std::string(RELIEF_TRADEOFF) + " --out '" +
                          dir.string() +
                          "' --size 64 --repetitions 1 --horizon-distance 64"
                          " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto rows = ReadTsv(dir / "tradeoff.tsv");
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows[0],
            (std::vector<std::string>{"method", "surface", "ns_per_pixel",
                                      "contrast_error", "percentile_error",
                                      "histogram_distance", "setup_ms"}));
  const std::set<std::string> methods = {
      "warp",           "diffuse",    "blackshot",          "2.5d-direct",
      "2.5d-ab",        "normal-map", "normal-map-horizon", "reference-fast",
      "reference-brute"};
  std::map<std::pair<std::string, std::string>, std::vector<double>> got;
  for (size_t r = 1; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), 7u) << r;
    std::vector<double> v;
    for (size_t c = 2; c < 7; ++c) {
      const double x = std::stod(rows[r][c]);  // "n/a" would throw
      EXPECT_TRUE(std::isfinite(x) && x >= 0) << rows[r][0] << " " << c;
      v.push_back(x);
    }
    EXPECT_GT(v[0], 0) << rows[r][0] << ": no time";
    got[{rows[r][0], rows[r][1]}] = v;
  }
  for (const std::string surface : {"low", "high"}) {
    for (const std::string& m : methods) {
      ASSERT_TRUE(got.count({m, surface})) << m << " " << surface;
    }
    for (const char* exact : {"reference-fast", "reference-brute"}) {
      const auto& v = got[{exact, surface}];
      EXPECT_EQ(v[1], 0) << exact;
      EXPECT_EQ(v[2], 0) << exact;
      EXPECT_EQ(v[3], 0) << exact;
    }
    const auto& direct = got[{"2.5d-direct", surface}];
    const auto& ab = got[{"2.5d-ab", surface}];
    for (int k = 1; k <= 3; ++k) {
      EXPECT_NEAR(direct[k], ab[k], 0.02 * direct[k] + 0.05) << k;
    }
    // Shadows from the horizon map bring the normal map closer.
    const double with_shadows = got[{"normal-map-horizon", surface}][2];
    const double without = got[{"normal-map", surface}][2];
    EXPECT_LE(with_shadows, without + 1e-9) << surface;
  }
  EXPECT_EQ(rows.size(), 1 + 2 * methods.size());
  // 8 angles per method and surface.
  EXPECT_EQ(ReadTsv(dir / "curves.tsv").size(), 1 + 2 * methods.size() * 8);
  EXPECT_GT(fs::file_size(dir / "pareto.png"), 1000u);
  EXPECT_GT(fs::file_size(dir / "pareto.svg"), 1000u);
  fs::remove_all(dir);
}

}  // namespace
