#include "relief/protocols/procedures.h"

#include <gtest/gtest.h>

#include <cmath>

#include "protocols/internal/random.h"

namespace relief::protocols {
namespace {

constexpr double kTol = 1e-12;

// Feeds `responses` ('T' chose test, 'R' chose reference) and returns the
// levels presented before each.
std::vector<double> Feed(AdaptiveProcedure& p, const std::string& responses) {
  std::vector<double> levels;
  for (char r : responses) {
    const std::optional<double> level = p.Next();
    if (!level) break;
    levels.push_back(*level);
    p.AddResponse(*level, r == 'T');
  }
  return levels;
}

void ExpectLevels(const std::vector<double>& got,
                  const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i], want[i], kTol) << "trial " << i + 1;
  }
}

TEST(UpDownStaircaseTest, ThreeDownOneUpByHand) {
  UpDownStaircase::Options o;
  o.start = 0.10;
  o.up = 1;
  o.down = 3;
  o.step_sizes = {0.04, 0.02, 0.01};
  o.max_trials = 100;
  o.max_reversals = 3;
  UpDownStaircase s(o);
  // Worked by hand:
  //  1-3  0.10 TTT -> down 0.04 to 0.06 (first move: no reversal)
  //  4-6  0.06 TTT -> down to 0.02
  //  7    0.02 R   -> up: reversal 1 at 0.02, now step 0.02 -> 0.04
  //  8-10 0.04 TTR -> up again (no reversal; the R resets the run) -> 0.06
  // 11-13 0.06 TTT -> down: reversal 2 at 0.06, step 0.01 -> 0.05
  // 14    0.05 R   -> up: reversal 3 at 0.05 -> 0.06; 3 reversals: done
  const std::vector<double> levels = Feed(s, "TTTTTTRTTRTTTRTTT");
  ExpectLevels(levels, {0.10, 0.10, 0.10, 0.06, 0.06, 0.06, 0.02, 0.04, 0.04,
                        0.04, 0.06, 0.06, 0.06, 0.05});
  EXPECT_EQ(s.end(), ProcedureEnd::kReversals);
  EXPECT_FALSE(s.Next().has_value());
  EXPECT_EQ(s.trials(), 14);
  ASSERT_EQ(s.reversals(), 3);
  EXPECT_NEAR(s.reversal_levels()[0], 0.02, kTol);
  EXPECT_NEAR(s.reversal_levels()[1], 0.06, kTol);
  EXPECT_NEAR(s.reversal_levels()[2], 0.05, kTol);
  EXPECT_NEAR(s.level(), 0.06, kTol);
  EXPECT_DOUBLE_EQ(s.guess_rate(), 0.5);
}

TEST(UpDownStaircaseTest, OneUpOneDownWithDecibelSteps) {
  UpDownStaircase::Options o;
  o.start = 0.2;
  o.min = 0.001;
  o.up = 1;
  o.down = 1;
  o.step_sizes = {6.0};
  o.step_type = StepType::kDecibel;
  o.max_trials = 4;
  UpDownStaircase s(o);
  const double f = std::pow(10.0, 6.0 / 20.0);
  ExpectLevels(Feed(s, "TTRT"), {0.2, 0.2 / f, 0.2 / f / f, 0.2 / f});
  EXPECT_EQ(s.end(), ProcedureEnd::kMaxTrials);
  EXPECT_EQ(s.reversals(), 2);
}

TEST(UpDownStaircaseTest, LogStepsAndClampingAtTheRange) {
  UpDownStaircase::Options o;
  o.start = 0.5;
  o.min = 0.01;
  o.max = 0.6;
  o.up = 1;
  o.down = 1;
  o.step_sizes = {1.0};  // a factor of 10
  o.step_type = StepType::kLog;
  o.max_trials = 5;
  UpDownStaircase s(o);
  // 0.5 T -> 0.05; T -> 0.005 clamped to 0.01; R -> 0.1; R -> 1 clamped 0.6
  ExpectLevels(Feed(s, "TTRRT"), {0.5, 0.05, 0.01, 0.1, 0.6});
}

TEST(UpDownStaircaseTest, ReversalRuleWaitsForMinTrials) {
  UpDownStaircase::Options o;
  o.start = 0.1;
  o.up = 1;
  o.down = 1;
  o.step_sizes = {0.01};
  o.max_trials = 20;
  o.min_trials = 6;
  o.max_reversals = 2;
  UpDownStaircase s(o);
  // T R T: reversals after trials 2 and 3, but min_trials = 6.
  EXPECT_EQ(Feed(s, "TRTRTR").size(), 6u);
  EXPECT_EQ(s.end(), ProcedureEnd::kReversals);
  EXPECT_EQ(s.reversals(), 5);
}

TEST(UpDownStaircaseTest, OptionsSayWhatIsWrong) {
  UpDownStaircase::Options o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.step_sizes = {};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "no step sizes");
  o.step_sizes = {0.1};
  o.step_type = StepType::kLog;
  o.min = 0;
  EXPECT_FALSE(o.IsValid(&why));
  o = {};
  o.start = 2;
  EXPECT_FALSE(o.IsValid(&why));
}

TEST(UpDownStaircaseTest, ReplayReproducesTheState) {
  UpDownStaircase::Options o;
  o.start = 0.3;
  o.step_sizes = {0.05, 0.02};
  o.max_trials = 60;
  UpDownStaircase a(o), b(o);
  internal::Rng rng(4);
  std::vector<std::pair<double, bool>> history;
  for (int i = 0; i < 40; ++i) {
    const double level = *a.Next();
    const bool r = rng.Uniform() < 0.7;
    a.AddResponse(level, r);
    history.emplace_back(level, r);
  }
  for (const auto& [level, r] : history) b.AddResponse(level, r);
  EXPECT_EQ(a.Next(), b.Next());
  EXPECT_EQ(a.reversal_levels(), b.reversal_levels());
}

TEST(QuestTest, MovesDownAfterTestChoicesAndUpAfterReferenceChoices) {
  QuestProcedure::Options o;
  o.prior_mean = 0.2;
  o.prior_sd = 0.2;
  o.max_trials = 10;
  QuestProcedure q(o);
  const double start = *q.Next();
  EXPECT_NEAR(start, q.posterior_mean(), kTol);
  q.AddResponse(start, true);
  const double after_yes = *q.Next();
  EXPECT_LT(after_yes, start);
  q.AddResponse(after_yes, false);
  EXPECT_GT(*q.Next(), after_yes);
  EXPECT_DOUBLE_EQ(q.guess_rate(), 0.5);
}

TEST(QuestTest, ConvergesOnAKnownObserversThreshold) {
  // A simulated Weibull observer with threshold 0.08 (F = 0.5 there).
  const double beta = 3.5, threshold = 0.08;
  const double alpha =
      analysis::AlphaForThreshold(analysis::Family::kWeibull, threshold, beta);
  QuestProcedure::Options o;
  o.prior_mean = 0.25;
  o.prior_sd = 0.3;
  o.beta = beta;
  o.lapse = 0.01;
  o.max_trials = 200;
  QuestProcedure q(o);
  internal::Rng rng(99);
  while (auto level = q.Next()) {
    const double p = analysis::Psi(analysis::Family::kWeibull, *level, alpha,
                                   beta, 0.5, 0.01);
    q.AddResponse(*level, rng.Uniform() < p);
  }
  EXPECT_EQ(q.end(), ProcedureEnd::kMaxTrials);
  EXPECT_NEAR(q.posterior_mean(), threshold, 0.015);
  EXPECT_LT(q.posterior_sd(), 0.02);
}

TEST(QuestTest, StopsOnPrecision) {
  QuestProcedure::Options o;
  o.prior_mean = 0.1;
  o.prior_sd = 0.05;
  o.max_trials = 500;
  o.min_trials = 3;
  o.stop_sd = 0.02;
  QuestProcedure q(o);
  int n = 0;
  while (auto level = q.Next()) {
    q.AddResponse(*level, n % 4 != 0);
    ++n;
  }
  EXPECT_EQ(q.end(), ProcedureEnd::kPrecision);
  EXPECT_GE(n, 3);
  EXPECT_LT(n, 500);
  EXPECT_LT(q.posterior_sd(), 0.02);
}

TEST(QuestTest, GridMidpointsNeverReachZero) {
  QuestProcedure::Options o;
  o.min = 0;
  o.max = 1;
  o.grid_points = 11;
  QuestProcedure q(o);
  ASSERT_EQ(q.grid().size(), 11u);
  EXPECT_NEAR(q.grid().front(), 0.5 / 11, kTol);
  EXPECT_NEAR(q.grid().back(), 1 - 0.5 / 11, kTol);
}

}  // namespace
}  // namespace relief::protocols
