// The population (hierarchical) tan-power model: its quadrature against
// brute-force integration, its gradient, recovery of a simulated
// population, the likelihood-ratio test of k = 1, shrinkage, degenerate
// inputs and `relief analyse --model hierarchical` end to end.
#include "relief/analysis/population.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "analysis/internal/population_likelihood.h"
#include "relief/analysis/psychometric_fit.h"

namespace relief::analysis {
namespace {

namespace fs = std::filesystem;

struct Truth {
  int observers = 12;
  int trials = 40;  // per level and angle
  std::vector<double> theta = {20, 40, 60, 75};
  std::vector<double> levels = {0.004, 0.008, 0.016, 0.032,
                                0.064, 0.128, 0.256};
  double kappa = 0.05;
  double k = 1.0;
  double sd_log_kappa = 0.3;
  double sd_k = 0.25;
  double correlation = 0.0;
  double beta = 3.0;
  std::vector<double> betas;  // per observer, when given
  double lapse = 0.02;
};

// Observers drawn from the population, answering a 2AFC design with
// Weibull psychometric functions (the simulated observer's model).
std::vector<ObserverCurves> Simulate(const Truth& t, std::uint64_t seed,
                                     std::vector<double>* true_k = nullptr) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<ObserverCurves> data;
  for (int i = 0; i < t.observers; ++i) {
    const double z1 = normal(rng), z2 = normal(rng);
    const double kappa = t.kappa * std::exp(t.sd_log_kappa * z1);
    const double k =
        t.k + t.sd_k * (t.correlation * z1 +
                        std::sqrt(1 - t.correlation * t.correlation) * z2);
    if (true_k) true_k->push_back(k);
    ObserverCurves obs;
    obs.observer = "o";
    obs.observer += std::to_string(i + 1);
    for (double theta : t.theta) {
      CurveData c;
      c.theta_deg = theta;
      const double beta = t.betas.empty() ? t.beta : t.betas[i];
      const double alpha = AlphaForThreshold(
          Family::kWeibull, TanPowerThreshold(kappa, k, theta), beta);
      for (double x : t.levels) {
        std::binomial_distribution<int> bin(
            t.trials, Psi(Family::kWeibull, x, alpha, beta, 0.5, t.lapse));
        c.points.push_back({x, t.trials, bin(rng)});
      }
      obs.curves.push_back(std::move(c));
    }
    data.push_back(std::move(obs));
  }
  return data;
}

PopulationOptions Options(int nodes, bool profile) {
  PopulationOptions o;
  o.family = Family::kWeibull;
  o.guess = {false, 0.5, 0.0, 0.5};
  o.lapse = {true, 0.0, 0.0, 0.06};
  o.quadrature_points = nodes;
  o.profile_intervals = profile;
  o.threads = 2;
  return o;
}

void ExpectFinite(const PopulationEstimate& e) {
  for (const auto& v : {e.value, e.se, e.lo, e.hi}) {
    if (v) {
      EXPECT_TRUE(std::isfinite(*v));
    }
  }
}

void ExpectFinite(const PopulationFit& f) {
  for (const PopulationEstimate* e :
       {&f.kappa, &f.k, &f.sd_log_kappa, &f.sd_k, &f.correlation, &f.guess,
        &f.lapse, &f.beta}) {
    ExpectFinite(*e);
  }
  EXPECT_TRUE(std::isfinite(f.loglik));
  EXPECT_TRUE(std::isfinite(f.k_test.statistic));
  for (const PopulationObserver& o : f.observers) {
    ExpectFinite(o.kappa);
    ExpectFinite(o.k);
    EXPECT_TRUE(std::isfinite(o.beta));
    for (double t : o.threshold) EXPECT_TRUE(std::isfinite(t));
  }
}

TEST(GaussHermite, IntegratesPolynomialsExactly) {
  const double root_pi = std::sqrt(M_PI);
  for (int q : {1, 3, 5, 7, 9, 20}) {
    std::vector<double> t, w;
    internal::GaussHermite(q, &t, &w);
    double m0 = 0, m2 = 0, m4 = 0, m1 = 0;
    for (int i = 0; i < q; ++i) {
      m0 += w[i];
      m1 += w[i] * t[i];
      m2 += w[i] * t[i] * t[i];
      m4 += w[i] * std::pow(t[i], 4);
    }
    EXPECT_NEAR(m0, root_pi, 1e-13) << q;
    EXPECT_NEAR(m1, 0.0, 1e-13) << q;
    if (q >= 2) {
      EXPECT_NEAR(m2, root_pi / 2, 1e-12) << q;
    }
    if (q >= 3) {
      EXPECT_NEAR(m4, 3 * root_pi / 4, 1e-11) << q;
    }
  }
}

TEST(PopulationLikelihood, WeibullFastPathEqualsPublicFunction) {
  for (double x : {0.0, 0.001, 0.03, 0.05, 0.2, 3.0}) {
    for (double threshold : {0.01, 0.05, 0.4}) {
      for (double beta : {0.5, 3.0, 12.0}) {
        const internal::PopulationCell c = internal::MakeCell(x, 10, 5, 0.0);
        double f, d_eta, d_lb;
        internal::WeibullAtLogThreshold(c, std::log(threshold), beta, &f,
                                        &d_eta, &d_lb);
        const SigmoidAtThreshold s =
            EvaluateAtThreshold(Family::kWeibull, x, threshold, beta);
        EXPECT_NEAR(f, s.f, 1e-14) << x << " " << threshold << " " << beta;
        EXPECT_NEAR(d_eta, s.df_dthreshold * threshold, 1e-12);
        EXPECT_NEAR(d_lb, s.df_dbeta * beta, 1e-12);
      }
    }
  }
}

// One observer's cells and parameters for the likelihood checks.
internal::PopulationModel TinyModel(Family family) {
  internal::PopulationModel m;
  m.family = family;
  m.shared_beta = false;
  std::vector<internal::PopulationCell> cells;
  const int k[2][3] = {{5, 7, 9}, {6, 9, 10}};
  const double theta[2] = {30, 60};
  const double x[3] = {0.02, 0.05, 0.1};
  for (int a = 0; a < 2; ++a) {
    for (int l = 0; l < 3; ++l) {
      cells.push_back(internal::MakeCell(
          x[l], 10, k[a][l], std::log(std::tan(theta[a] * M_PI / 180))));
    }
  }
  m.observers = {cells};
  return m;
}

std::vector<double> TinyParams(Family family) {
  std::vector<double> p(internal::kFirstLogBeta + 1);
  p[internal::kMuLogKappa] = std::log(0.05);
  p[internal::kMuK] = 1.0;
  p[internal::kSdLogKappa] = 0.4;
  p[internal::kSdK] = 0.5;
  p[internal::kCorrAngle] = 0.6;
  p[internal::kGuess] = 0.5;
  p[internal::kLapse] = 0.03;
  p[internal::kFirstLogBeta] =
      std::log(family == Family::kWeibull ? 3.0 : 0.02);
  return p;
}

// The marginal likelihood by the trapezoid rule on a fine grid over
// z in [-8, 8]^2, computed here from the public psychometric function.
double BruteForceLogMarginal(Family family, const std::vector<double>& p) {
  const internal::PopulationModel m = TinyModel(family);
  const double h = 0.02;
  const int n = static_cast<int>(16 / h);
  const double beta = std::exp(p[internal::kFirstLogBeta]);
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const double z1 = -8 + h * i, z2 = -8 + h * j;
      const double log_kappa =
          p[internal::kMuLogKappa] + p[internal::kSdLogKappa] * z1;
      const double k =
          p[internal::kMuK] +
          p[internal::kSdK] * (std::sin(p[internal::kCorrAngle]) * z1 +
                               std::cos(p[internal::kCorrAngle]) * z2);
      double like = std::exp(-0.5 * (z1 * z1 + z2 * z2)) / (2 * M_PI);
      for (const internal::PopulationCell& c : m.observers[0]) {
        const double threshold = std::exp(log_kappa - k * c.log_tan);
        const double alpha = AlphaForThreshold(family, threshold, beta);
        const double psi = Psi(family, c.x, alpha, beta, p[internal::kGuess],
                               p[internal::kLapse]);
        like *= std::exp(c.log_choose) * std::pow(psi, c.k) *
                std::pow(1 - psi, c.n - c.k);
      }
      const double wi = (i == 0 || i == n) ? 0.5 : 1.0;
      const double wj = (j == 0 || j == n) ? 0.5 : 1.0;
      sum += wi * wj * like;
    }
  }
  return std::log(sum * h * h);
}

TEST(PopulationLikelihood, AdaptiveQuadratureMatchesBruteForce) {
  for (Family family : {Family::kWeibull, Family::kNormal}) {
    const internal::PopulationModel m = TinyModel(family);
    const std::vector<double> p = TinyParams(family);
    const double exact = BruteForceLogMarginal(family, p);
    // The rule as the fits place it: at the mode, then refined to the
    // conditional moments.
    const internal::ProductRule nodes(9);
    const internal::ObserverRule rule =
        internal::AdaptRule(m, 0, p.data(), internal::ObserverRule(), &nodes);
    const double q25 = internal::MarginalLogLik(
        m, 0, p.data(), rule, internal::ProductRule(25), nullptr);
    const double q9 =
        internal::MarginalLogLik(m, 0, p.data(), rule, nodes, nullptr);
    const internal::ObserverRule mode =
        internal::AdaptRule(m, 0, p.data(), internal::ObserverRule());
    const double laplace = internal::MarginalLogLik(
        m, 0, p.data(), mode, internal::ProductRule(1), nullptr);
    // 60 trials: a skewed posterior, so Q converges slowly but surely.
    EXPECT_NEAR(q25, exact, 1e-6) << FamilyName(family);
    EXPECT_NEAR(q9, exact, 1e-3) << FamilyName(family);
    // Laplace is the one-node rule at the mode: close, and less accurate.
    EXPECT_NEAR(laplace, exact, 0.5) << FamilyName(family);
    EXPECT_LT(std::fabs(q9 - exact), std::fabs(laplace - exact));
    // The same value from a rule placed elsewhere first (the adaptation
    // finds the same mode).
    internal::ObserverRule far;
    far.centre[0] = 3.0;
    far.centre[1] = -2.0;
    const internal::ObserverRule again =
        internal::AdaptRule(m, 0, p.data(), far, &nodes);
    EXPECT_NEAR(again.centre[0], rule.centre[0], 1e-6);
    EXPECT_NEAR(again.centre[1], rule.centre[1], 1e-6);
  }
}

TEST(PopulationLikelihood, GradientMatchesFiniteDifferences) {
  for (Family family : {Family::kWeibull, Family::kLogistic}) {
    const internal::PopulationModel m = TinyModel(family);
    const std::vector<double> p = TinyParams(family);
    const internal::ObserverRule rule =
        internal::AdaptRule(m, 0, p.data(), internal::ObserverRule());
    const internal::ProductRule nodes(5);
    std::vector<double> g(p.size(), 0.0);
    internal::MarginalLogLik(m, 0, p.data(), rule, nodes, g.data());
    for (size_t j = 0; j < p.size(); ++j) {
      const double h = 1e-6;
      std::vector<double> pp = p, pm = p;
      pp[j] += h;
      pm[j] -= h;
      const double fd =
          (internal::MarginalLogLik(m, 0, pp.data(), rule, nodes, nullptr) -
           internal::MarginalLogLik(m, 0, pm.data(), rule, nodes, nullptr)) /
          (2 * h);
      EXPECT_NEAR(g[j], fd, 1e-6 * std::max(1.0, std::fabs(fd)))
          << FamilyName(family) << " parameter " << j;
    }
  }
}

// 20 observers x 1,120 trials: the population mean of log kappa and k
// are known to about sd / sqrt(20) (0.07 and 0.06); the estimates must lie
// within 3.5 of their own standard errors, which must be of that size.
TEST(Population, RecoversKnownPopulation) {
  Truth t;
  t.observers = 20;
  t.correlation = 0.4;
  const auto data = Simulate(t, 7);
  auto r = FitPopulation(Options(5, false), data);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PopulationFit& f = *r;
  ExpectFinite(f);
  EXPECT_TRUE(f.converged);
  ASSERT_TRUE(f.kappa.value && f.kappa.se && f.k.value && f.k.se);
  const double se_log_kappa = *f.kappa.se / *f.kappa.value;
  EXPECT_GT(se_log_kappa, 0.03);
  EXPECT_LT(se_log_kappa, 0.15);
  EXPECT_GT(*f.k.se, 0.03);
  EXPECT_LT(*f.k.se, 0.15);
  EXPECT_LT(std::fabs(std::log(*f.kappa.value / t.kappa)), 3.5 * se_log_kappa);
  EXPECT_LT(std::fabs(*f.k.value - t.k), 3.5 * *f.k.se);
  // SDs: sampling SD about sd / sqrt(2 n), 0.05 here.
  EXPECT_NEAR(*f.sd_log_kappa.value, t.sd_log_kappa, 0.15);
  EXPECT_NEAR(*f.sd_k.value, t.sd_k, 0.15);
  ASSERT_TRUE(f.lapse.value);
  EXPECT_NEAR(*f.lapse.value, t.lapse, 0.02);
  EXPECT_LT(f.quadrature_error, 0.01);
  EXPECT_EQ(f.observers.size(), 20u);
  EXPECT_EQ(f.n_trials, 20 * 4 * 7 * 40);
}

// The interval and the test come from the same likelihood: 1 lies outside
// the profile interval of k exactly when the test rejects k = 1 at 5 %.
TEST(Population, ProfileIntervalsAndTestAgree) {
  Truth t;
  t.observers = 8;
  t.trials = 30;
  const auto data = Simulate(t, 11);
  auto r = FitPopulation(Options(5, true), data);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PopulationFit& f = *r;
  ExpectFinite(f);
  for (const PopulationEstimate* e : {&f.kappa, &f.k}) {
    ASSERT_TRUE(e->se);
    ASSERT_TRUE(e->lo && e->hi) << e->note;
    EXPECT_LT(*e->lo, *e->value);
    EXPECT_GT(*e->hi, *e->value);
    // Roughly value +- 1.96 SE (the profile need not be symmetric).
    const double half = 0.5 * (*e->hi - *e->lo);
    EXPECT_GT(half, 1.2 * *e->se);
    EXPECT_LT(half, 3.0 * *e->se);
  }
  for (const PopulationEstimate* e : {&f.sd_log_kappa, &f.sd_k}) {
    ASSERT_TRUE(e->lo && e->hi) << e->note;
    EXPECT_GE(*e->lo, 0.0);
    EXPECT_LE(*e->lo, *e->value);
    EXPECT_GT(*e->hi, *e->value);
  }
  ASSERT_TRUE(f.k_test.p_value);
  EXPECT_GE(f.k_test.statistic, 0.0);
  EXPECT_NEAR(f.k_test.statistic, 2 * (f.loglik - f.k_test.loglik_null), 1e-9);
  const bool outside = 1.0 < *f.k.lo || 1.0 > *f.k.hi;
  if (std::fabs(*f.k_test.p_value - 0.05) > 0.005) {
    EXPECT_EQ(outside, *f.k_test.p_value < 0.05);
  }
  // 8 observers: the chi^2 reference is flagged as approximate.
  EXPECT_FALSE(f.k_test.chi2_reliable);
}

TEST(Population, TestOfKEqualOne) {
  Truth t;
  t.observers = 10;
  t.sd_k = 0.1;
  // Data with k = 1: a chi^2_1 statistic (here below its 99.9 % point).
  auto null = FitPopulation(Options(5, false), Simulate(t, 3));
  ASSERT_TRUE(null.ok()) << null.status().message();
  EXPECT_GE(null->k_test.statistic, 0.0);
  EXPECT_LT(null->k_test.statistic, 10.83);
  // Data with k = 1.5, 5 SEs away: the test rejects.
  t.k = 1.5;
  auto alt = FitPopulation(Options(5, false), Simulate(t, 3));
  ASSERT_TRUE(alt.ok()) << alt.status().message();
  EXPECT_GT(alt->k_test.statistic, 25.0);
  ASSERT_TRUE(alt->k_test.p_value);
  EXPECT_LT(*alt->k_test.p_value, 1e-6);
  EXPECT_NEAR(*alt->k.value, 1.5, 0.25);
}

// The conditional estimates are pulled towards the population: closer to
// it than each observer's own tan-power fit, and less spread than the
// fitted between-observer SD.
TEST(Population, ConditionalEstimatesShrink) {
  Truth t;
  t.observers = 8;
  t.trials = 15;  // sparse: much to shrink
  const auto data = Simulate(t, 5);
  auto r = FitPopulation(Options(5, false), data);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PopulationFit& f = *r;
  double own = 0.0, conditional = 0.0;
  for (size_t i = 0; i < data.size(); ++i) {
    PsychometricFitOptions o;
    o.family = Family::kWeibull;
    o.guess = {false, 0.5, 0.0, 0.5};
    o.lapse = {false, *f.lapse.value, 0.0, 0.06};
    o.models = {ThetaModel::kTanPower};
    const PsychometricSummary s = FitPsychometric(o, data[i].curves);
    const ModelFit* m = s.Find(ThetaModel::kTanPower);
    ASSERT_TRUE(m && m->k.value);
    own += std::pow(*m->k.value - *f.k.value, 2);
    conditional += std::pow(*f.observers[i].k.value - *f.k.value, 2);
  }
  EXPECT_LT(conditional, own);
  // Each observer's conditional SD is below the population's SD (its own
  // trials add information to the population's).
  for (const PopulationObserver& o : f.observers) {
    EXPECT_GT(o.k_sd, 0.0);
    EXPECT_LT(o.k_sd, *f.sd_k.value);
    EXPECT_LT(o.log_kappa_sd, *f.sd_log_kappa.value);
    ASSERT_TRUE(o.k.lo && o.k.hi);
    EXPECT_LT(*o.k.lo, *o.k.value);
  }
}

std::string Refusal(const std::vector<ObserverCurves>& data) {
  auto r = FitPopulation(Options(5, false), data);
  EXPECT_FALSE(r.ok());
  if (r.ok()) return "";
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
  EXPECT_EQ(r.status().message().find('\n'), std::string::npos);
  return r.status().message();
}

TEST(Population, DegenerateInputsAreRefusedInOneLine) {
  Truth t;
  t.observers = 3;
  t.trials = 10;
  auto data = Simulate(t, 1);
  // One observer.
  EXPECT_NE(Refusal({data[0]}).find("at least 2 observers"), std::string::npos);
  // One angle.
  auto one_angle = data;
  for (auto& o : one_angle) o.curves.resize(1);
  EXPECT_NE(Refusal(one_angle).find("2 distinct angles"), std::string::npos);
  // 90 degrees, and no angle at all.
  auto ninety = data;
  ninety[1].curves[2].theta_deg = 90.0;
  std::string e = Refusal(ninety);
  EXPECT_NE(e.find("theta_deg 90"), std::string::npos) << e;
  EXPECT_NE(e.find("o2"), std::string::npos) << e;
  auto none = data;
  none[0].curves[0].theta_deg.reset();
  EXPECT_NE(Refusal(none).find("without theta_deg"), std::string::npos);
  // Every response "yes".
  auto all_yes = data;
  for (auto& o : all_yes) {
    for (auto& c : o.curves) {
      for (auto& p : c.points) p.k = p.n;
    }
  }
  EXPECT_NE(Refusal(all_yes).find("every response"), std::string::npos);
}

TEST(Population, DegenerateObserversGiveWarningsNotNan) {
  Truth t;
  t.observers = 5;
  t.trials = 20;
  auto data = Simulate(t, 2);
  // One observer answered "yes" to everything (left out, said so); another
  // saw one angle only (its k comes from the population).
  for (auto& c : data[1].curves) {
    for (auto& p : c.points) p.k = p.n;
  }
  data[3].curves.resize(1);
  auto r = FitPopulation(Options(5, true), data);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectFinite(*r);
  bool left_out = false, one_angle = false;
  for (const std::string& w : r->warnings) {
    left_out = left_out || (w.find("o2") != std::string::npos &&
                            w.find("left out") != std::string::npos);
    one_angle = one_angle || (w.find("o4") != std::string::npos &&
                              w.find("one angle") != std::string::npos);
  }
  EXPECT_TRUE(left_out);
  EXPECT_TRUE(one_angle);
  EXPECT_EQ(r->n_observers, 4);
  ASSERT_EQ(r->observers.size(), 4u);
  EXPECT_EQ(r->observers[1].observer, "o3");
  // The one-angle observer's k is the population's, give or take.
  ASSERT_TRUE(r->observers[2].k.value && r->k.value);
  EXPECT_NEAR(*r->observers[2].k.value, *r->k.value, 2 * *r->sd_k.value + 0.05);
}

// Identical observers: no between-observer spread to find.
TEST(Population, IdenticalObserversHaveSmallSds) {
  Truth t;
  t.observers = 6;
  t.sd_log_kappa = 0.0;
  t.sd_k = 0.0;
  auto r = FitPopulation(Options(5, true), Simulate(t, 4));
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectFinite(*r);
  EXPECT_LT(*r->sd_log_kappa.value, 0.12);
  EXPECT_LT(*r->sd_k.value, 0.12);
  ASSERT_TRUE(r->sd_k.lo);
  EXPECT_LT(*r->sd_k.lo, 0.05);
  EXPECT_NEAR(*r->k.value, 1.0, 0.15);
}

// Each observer its own spread: the shallow observers' beta comes out
// below the steep ones'.
TEST(Population, SpreadPerObserver) {
  Truth t;
  t.observers = 6;
  t.betas = {1.5, 1.5, 1.5, 5.0, 5.0, 5.0};
  PopulationOptions o = Options(5, false);
  o.spread = PopulationSpread::kPerObserver;
  auto r = FitPopulation(o, Simulate(t, 8));
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectFinite(*r);
  EXPECT_FALSE(r->beta.value);  // no shared spread
  double shallow = 0.0, steep = 0.0;
  for (int i = 0; i < 3; ++i) shallow = std::max(shallow, r->observers[i].beta);
  steep = r->observers[3].beta;
  for (int i = 3; i < 6; ++i) steep = std::min(steep, r->observers[i].beta);
  EXPECT_LT(shallow, steep);
  EXPECT_NEAR(*r->k.value, 1.0, 0.3);
}

TEST(PopulationOptions, Validity) {
  PopulationOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.quadrature_points = 1;
  EXPECT_FALSE(o.IsValid(&why));
  o.quadrature_points = 26;
  EXPECT_FALSE(o.IsValid(&why));
  o = PopulationOptions();
  o.lapse = {false, 0.6, 0.0, 0.06};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(ParseRandomEffectsForm("independent"),
            RandomEffectsForm::kIndependent);
  EXPECT_FALSE(ParseRandomEffectsForm("diagonal"));
  EXPECT_EQ(ParsePopulationSpread("shared"), PopulationSpread::kShared);
}

// ---- relief analyse --model hierarchical ----------------------------------

fs::path Scratch(const std::string& name) {
  const fs::path p =
      fs::path(RELIEF_BINARY_DIR) / "tests/analysis/scratch" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int RunRelief(const std::string& args) {
  const std::string cmd = std::string(RELIEF_BINARY_DIR) + "/relief analyse " +
                          args + " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WEXITSTATUS(status);
}

// An aggregated table (observer, theta_deg, x, n, k) of simulated observers.
std::string Table(const fs::path& path, int observers, double theta_last) {
  Truth t;
  t.observers = observers;
  t.trials = 20;
  t.theta = {30, theta_last};
  t.levels = {0.01, 0.02, 0.04, 0.08, 0.16};
  std::ofstream f(path);
  f << "observer\ttheta_deg\tx\tn\tk\n";
  for (const ObserverCurves& o : Simulate(t, 9)) {
    for (const CurveData& c : o.curves) {
      for (const BinomialPoint& p : c.points) {
        f << o.observer << "\t" << *c.theta_deg << "\t" << p.x << "\t" << p.n
          << "\t" << p.k << "\n";
      }
    }
  }
  return path.string();
}

TEST(PopulationCommand, WritesItsOutputsAndRefusesWhatItCannotFit) {
  const fs::path dir = Scratch("population_cli");
  const std::string table = Table(dir / "t.tsv", 4, 60);
  const std::string common =
      " --family weibull --guess 0.5 --lapse 0.02 --quadrature-points 5";
  const fs::path out = dir / "out";
  ASSERT_EQ(RunRelief(table + " --out " + out.string() +
                      " --model hierarchical" + common),
            0);
  for (const char* f :
       {"population.tsv", "population_observers.tsv", "population.png",
        "population.svg", "fits.json", "report.html", "fits.tsv"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  for (const char* f :
       {"population.tsv", "population_observers.tsv", "fits.json"}) {
    const std::string text = Read(out / f);
    // "nan" as a value, not inside a word ("provenance").
    EXPECT_FALSE(
        std::regex_search(text, std::regex("(^|[^A-Za-z])nan($|[^A-Za-z])")))
        << f;
    EXPECT_EQ(text.find("\tinf"), std::string::npos) << f;
    EXPECT_EQ(text.find("-inf"), std::string::npos) << f;
  }
  EXPECT_NE(Read(out / "fits.json").find("\"population\""), std::string::npos);
  EXPECT_NE(Read(out / "report.html").find("Population model"),
            std::string::npos);
  EXPECT_NE(Read(out / "population.tsv").find("lrt_p_chi2"), std::string::npos);
  // "population" is a synonym.
  EXPECT_EQ(RunRelief(table + " --out " + (dir / "o2").string() +
                      " --model population,tanpower --random-effects "
                      "independent --population-spread observer" +
                      common),
            0);
  EXPECT_NE(Read(dir / "o2" / "population.tsv").find("independent\tobserver"),
            std::string::npos);
  // One observer, an angle of 90 degrees, flags without the model, a bad
  // node count: exit 2.
  const std::string one = Table(dir / "one.tsv", 1, 60);
  EXPECT_EQ(RunRelief(one + " --out " + (dir / "o3").string() +
                      " --model hierarchical" + common),
            2);
  const std::string ninety = Table(dir / "ninety.tsv", 3, 90);
  EXPECT_EQ(RunRelief(ninety + " --out " + (dir / "o4").string() +
                      " --model hierarchical" + common),
            2);
  EXPECT_EQ(RunRelief(table + " --out " + (dir / "o5").string() +
                      " --random-effects independent"),
            2);
  EXPECT_EQ(RunRelief(table + " --out " + (dir / "o6").string() +
                      " --model hierarchical --quadrature-points 40"),
            2);
}

}  // namespace
}  // namespace relief::analysis
