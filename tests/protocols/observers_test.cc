#include "relief/protocols/observers.h"

#include <gtest/gtest.h>

#include <map>

#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

using stimuli::Mode;

Protocol Example(const std::string& name) {
  LoadResult r = LoadProtocol(testing::ExamplesDir() + "/" + name);
  EXPECT_TRUE(r.ok()) << name;
  return *r.protocol;
}

ObserverModel Model(const std::string& spec) {
  const ModelParse m = ParseObserverModel(spec);
  EXPECT_TRUE(m.model.has_value()) << spec << ": " << m.error;
  return m.model.value_or(ObserverModel{});
}

Trial MakeTrial(int number, double s, double theta, Mode reference_mode) {
  Trial t;
  t.number = number;
  t.test.mode = Mode::k25D;
  t.test.s = s;
  t.test.theta_deg = theta;
  t.reference.mode = reference_mode;
  t.reference.theta_deg = theta;
  t.s = s;
  return t;
}

TEST(ModelParseTest, ReadsTheSpecExamples) {
  const ObserverModel m = Model(
      "psychometric:family=weibull,kappa=0.05,k=1,beta=3,lapse=0.02,seed=7");
  EXPECT_EQ(m.kind, ObserverModel::Kind::kPsychometric);
  EXPECT_EQ(m.family, analysis::Family::kWeibull);
  EXPECT_EQ(m.kappa, 0.05);
  EXPECT_EQ(m.k, 1);
  EXPECT_EQ(m.beta, 3);
  EXPECT_EQ(m.lapse, 0.02);
  EXPECT_EQ(m.seed, 7u);
  EXPECT_TRUE(m.realtime);
  const ObserverModel c = Model("contrast:noise=0.1,seed=7,realtime=false");
  EXPECT_EQ(c.kind, ObserverModel::Kind::kContrast);
  EXPECT_EQ(c.noise, 0.1);
  EXPECT_FALSE(c.realtime);
}

TEST(ModelParseTest, BadSpecsSayWhichKeyOrValue) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bayesian:x=1", "unknown model 'bayesian'"},
      {"psychometric:alpha=0.1", "needs beta="},
      {"psychometric:beta=3", "needs alpha= or kappa= and k="},
      {"psychometric:beta=3,alpha=0.1,kappa=0.05,k=1", "not both"},
      {"psychometric:beta=3,kappa=0.05", "needs both kappa= and k="},
      {"psychometric:beta=3,alpha=0.1,betta=2", "unknown key 'betta'"},
      {"psychometric:beta=abc,alpha=0.1", "beta=abc: not a number"},
      {"psychometric:beta=-1,alpha=0.1", "beta=-1: must be in (0"},
      {"psychometric:beta=3,alpha=0.1,lapse=1", "lapse=1: must be in [0, 1)"},
      {"psychometric:beta=3,alpha=0.1,family=probit", "family=probit"},
      {"psychometric:beta=3,alpha=0,family=weibull", "must be > 0"},
      {"psychometric:beta=3,alpha=0.1,beta=2", "given twice"},
      {"psychometric:beta=3,alpha=0.1,seed=-4", "seed=-4"},
      {"psychometric:beta=3,alpha=0.1,realtime=maybe", "realtime=maybe"},
      {"psychometric:beta=3,alpha=0.1,,", "expected KEY=VALUE"},
      {"contrast:noise=-0.1", "noise=-0.1"},
      {"contrast:beta=3", "unknown key 'beta' for the contrast model"},
      {"psychometric:beta=3,alpha=0.1,guess=0.6,lapse=0.5", "below 1"},
  };
  for (const auto& [spec, message] : cases) {
    const ModelParse m = ParseObserverModel(spec);
    EXPECT_FALSE(m.model.has_value()) << spec;
    EXPECT_NE(m.error.find(message), std::string::npos)
        << spec << " -> " << m.error;
  }
}

TEST(PsychometricObserverTest, ProbabilityIsPsiOfTheTrialsS) {
  const ObserverModel m =
      Model("psychometric:family=logistic,alpha=0.05,beta=0.02,lapse=0.04");
  PsychometricObserver o(m, 0.5, 1);
  for (double s : {0.0, 0.03, 0.05, 0.1}) {
    EXPECT_DOUBLE_EQ(
        o.Probability(MakeTrial(1, s, 40, Mode::kDiffuse)),
        analysis::Psi(analysis::Family::kLogistic, s, 0.05, 0.02, 0.5, 0.04));
  }
  // Against a 2.5d reference, x is the difference of the two s.
  Trial t = MakeTrial(1, 0.08, 40, Mode::k25D);
  t.reference.s = 0.03;
  EXPECT_DOUBLE_EQ(
      o.Probability(t),
      analysis::Psi(analysis::Family::kLogistic, 0.05, 0.05, 0.02, 0.5, 0.04));
}

TEST(PsychometricObserverTest, TanPowerLawSetsTheThresholdAtEachTheta) {
  const ObserverModel m =
      Model("psychometric:family=weibull,kappa=0.05,k=1,beta=3,lapse=0");
  PsychometricObserver o(m, 0.5, 1);
  for (double theta : {20.0, 40.0, 75.0}) {
    const double threshold = analysis::TanPowerThreshold(0.05, 1, theta);
    // At the threshold F = 0.5, so P = 0.5 + 0.5 * 0.5.
    EXPECT_NEAR(o.Probability(MakeTrial(1, threshold, theta, Mode::kDiffuse)),
                0.75, 1e-12)
        << theta;
  }
}

TEST(PsychometricObserverTest, ResponsesAreAFunctionOfSeedObserverAndTrial) {
  const ObserverModel m = Model("psychometric:alpha=0.05,beta=3,seed=7");
  PsychometricObserver a(m, 0.5, 1), b(m, 0.5, 1), other(m, 0.5, 2);
  int differ = 0, chose = 0;
  const int n = 4000;
  for (int i = 1; i <= n; ++i) {
    const Trial t = MakeTrial(i, 0.05, 40, Mode::kDiffuse);
    const bool x = a.Decide(t).chose_test;
    EXPECT_EQ(x, b.Decide(t).chose_test);
    EXPECT_EQ(x, a.Decide(t).chose_test);  // asking again changes nothing
    differ += x != other.Decide(t).chose_test;
    chose += x;
  }
  EXPECT_GT(differ, n / 5);
  // P = 0.5 + 0.5 (1 - exp(-1)^...) at alpha: F(alpha) = 1 - e^-1.
  const double p = 0.5 + 0.5 * (1 - std::exp(-1.0));
  EXPECT_NEAR(static_cast<double>(chose) / n, p, 0.025);
}

TEST(PsychometricObserverTest, ModeValuesPlaceNon25dItems) {
  const ObserverModel m = Model(
      "psychometric:family=normal,alpha=0,beta=0.05,guess=0,x_blackshot=0.05");
  PsychometricObserver o(m, 0.0, 1);
  Trial t;
  t.test.mode = Mode::kBlackshot;
  t.reference.mode = Mode::kDiffuse;
  EXPECT_NEAR(o.Probability(t), 0.5 * std::erfc(-1 / std::sqrt(2.0)), 1e-12);
  std::swap(t.test, t.reference);
  EXPECT_NEAR(o.Probability(t), 0.5 * std::erfc(1 / std::sqrt(2.0)), 1e-12);
}

TEST(MakeObserverTest, ChecksWhatNeedsTheProtocol) {
  Protocol p = Example("roughness-2afc.toml");
  p.factors.theta_deg.push_back(0);
  const ObserverMake law =
      MakeObserver(Model("psychometric:kappa=0.05,k=1,beta=3"), p, 1, nullptr);
  EXPECT_EQ(law.observer, nullptr);
  EXPECT_NE(law.error.find("(0, 90)"), std::string::npos);
  const ObserverMake contrast =
      MakeObserver(Model("contrast:noise=0.1"), p, 1, nullptr);
  EXPECT_EQ(contrast.observer, nullptr);
  EXPECT_NE(contrast.error.find("renderer"), std::string::npos);
}

// A fake renderer: the contrast of 2.5d grows with s and tan(theta), as the
// micro-facet model says; diffuse contrast is constant.
class FakeMeasure : public StimulusMeasure {
 public:
  std::optional<double> Contrast(const StimulusSpec& spec) override {
    ++calls;
    if (spec.texture == "builtin:gaussian-high") return std::nullopt;
    const double base = 0.2;
    if (spec.mode != Mode::k25D) return base;
    return base + spec.s * std::tan(spec.theta_deg * M_PI / 180);
  }
  int calls = 0;
};

TEST(ContrastObserverTest, ChoosesTheHigherContrastThroughItsNoise) {
  FakeMeasure measure;
  const ObserverModel m = Model("contrast:noise=0.02,seed=3");
  ContrastObserver o(m, 1, &measure);
  std::map<double, int> chose;
  const int n = 600;
  for (double s : {0.0, 0.02, 0.1}) {
    for (int i = 1; i <= n; ++i) {
      const SimulatedDecision d = o.Decide(MakeTrial(i, s, 45, Mode::kDiffuse));
      ASSERT_TRUE(d.test_contrast.has_value());
      EXPECT_NEAR(*d.test_contrast, 0.2 + s, 1e-12);
      EXPECT_EQ(*d.reference_contrast, 0.2);
      chose[s] += d.chose_test;
    }
  }
  EXPECT_EQ(measure.calls, 2 * 3 * n);
  // Difference / (noise * sqrt 2): 0 -> 50 %, 0.02 -> 76 %, 0.1 -> 100 %.
  EXPECT_NEAR(chose[0.0] / double(n), 0.5, 0.06);
  EXPECT_NEAR(chose[0.02] / double(n), 0.76, 0.06);
  EXPECT_GE(chose[0.1], n - 3);
}

TEST(ContrastObserverTest, GuessesWhenAContrastIsUndefined) {
  FakeMeasure measure;
  ContrastObserver o(Model("contrast:noise=0,seed=3"), 1, &measure);
  int chose = 0;
  for (int i = 1; i <= 1000; ++i) {
    Trial t = MakeTrial(i, 0.5, 45, Mode::kDiffuse);
    t.test.texture = "builtin:gaussian-high";
    const SimulatedDecision d = o.Decide(t);
    EXPECT_FALSE(d.test_contrast.has_value());
    chose += d.chose_test;
  }
  EXPECT_NEAR(chose / 1000.0, 0.5, 0.06);
}

}  // namespace
}  // namespace relief::protocols
