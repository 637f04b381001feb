#include "relief/analysis/paired_scaling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace relief::analysis {
namespace {

const std::vector<PairCount> kPairs = {
    {"2.5d", "diffuse", 30, 10},      {"2.5d", "warp", 35, 5},
    {"diffuse", "warp", 28, 12},      {"blackshot", "2.5d", 12, 28},
    {"blackshot", "diffuse", 18, 22}, {"blackshot", "warp", 25, 15}};

// Against statsmodels' binomial GLMs (tests/analysis/glm_reference.py
// --pairs).
TEST(PairedScaling, AgreesWithStatsmodels) {
  std::ifstream in(RELIEF_SOURCE_DIR
                   "/tests/analysis/data/pairs_reference.tsv");
  ASSERT_TRUE(in.good());
  std::string line;
  std::getline(in, line);
  int rows = 0;
  ScalingResult fits[2] = {FitScaling({ScalingMethod::kBradleyTerry}, kPairs),
                           FitScaling({ScalingMethod::kThurstone}, kPairs)};
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string method, item;
    double value, se, loglik, deviance;
    s >> method >> item >> value >> se >> loglik >> deviance;
    const ScalingResult& r = fits[method == "thurstone"];
    SCOPED_TRACE(method + " " + item);
    EXPECT_TRUE(r.converged);
    EXPECT_NEAR(r.loglik, loglik, 1e-9 * std::fabs(loglik));
    EXPECT_NEAR(r.deviance, deviance, 1e-6 * deviance);
    for (const ScaleValue& v : r.items) {
      if (v.item != item) continue;
      ++rows;
      EXPECT_NEAR(*v.value.value, value,
                  1e-7 * std::max(1.0, std::fabs(value)));
      if (se > 0) {
        EXPECT_NEAR(*v.value.se, se, 1e-5 * se);
      } else {
        EXPECT_FALSE(v.value.se.has_value());  // the fixed first item
      }
    }
  }
  EXPECT_EQ(rows, 8);
}

TEST(PairedScaling, BootstrapIntervalsBracketTheEstimates) {
  ScalingOptions o;
  o.bootstrap = 200;
  o.seed = 3;
  const ScalingResult r = FitScaling(o, kPairs);
  EXPECT_EQ(r.bootstrap_ok, 200);
  ASSERT_TRUE(r.deviance_p_mc.has_value());
  for (size_t j = 1; j < r.items.size(); ++j) {
    const Estimate& e = r.items[j].value;
    ASSERT_TRUE(e.lo && e.hi);
    EXPECT_LT(*e.lo, *e.value);
    EXPECT_GT(*e.hi, *e.value);
  }
}

TEST(PairedScaling, DegenerateComparisonsWarn) {
  // "warp" never wins; "gl" is compared with nobody connected to 2.5d.
  const std::vector<PairCount> pairs = {{"2.5d", "diffuse", 10, 5},
                                        {"diffuse", "warp", 8, 0},
                                        {"gl", "cpu", 3, 3},
                                        {"x", "x", 2, 2}};
  for (ScalingMethod m :
       {ScalingMethod::kBradleyTerry, ScalingMethod::kThurstone}) {
    const ScalingResult r = FitScaling({m}, pairs);
    EXPECT_GE(r.warnings.size(), 3u);
    for (const ScaleValue& v : r.items) {
      EXPECT_TRUE(std::isfinite(v.value.value.value_or(0.0)));
      EXPECT_TRUE(std::isfinite(v.value.se.value_or(0.0)));
    }
  }
  EXPECT_FALSE(FitScaling({}, {}).warnings.empty());
}

}  // namespace
}  // namespace relief::analysis
