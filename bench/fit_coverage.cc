// The coverage study of docs/ANALYSIS.md: simulated observers with known
// parameters (the default simulated observer of `relief simulate`: weibull,
// kappa 0.05, k 1, beta 3, lapse 0.02, 2AFC) on several designs, SETS data
// sets each; for thresholds (independent model, every angle), kappa and k
// (tanpower): bias and RMSE of the estimates, and the coverage of every 95 %
// interval kind (Wald, profile likelihood, parametric and nonparametric
// bootstrap percentile and BCa with B replicates, and the posterior of the
// default prior). Prints Markdown tables.
//
//   relief_fit_coverage [SETS] [B] [THREADS]     (defaults 200, 400, 2)
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "relief/analysis/psychometric_fit.h"

using namespace relief::analysis;

namespace {

constexpr double kKappa = 0.05, kK = 1.0, kBeta = 3.0, kLapse = 0.02;
const double kThetas[] = {20.0, 40.0, 60.0, 75.0};

struct Design {
  std::string name;
  int trials = 10;  // per level
  // Levels: fixed (the shipped protocol) or multiples of each angle's
  // threshold.
  std::vector<double> fixed_levels;
  std::vector<double> factors;
};

std::vector<CurveData> Simulate(const Design& d, std::mt19937_64& rng) {
  std::vector<CurveData> curves;
  for (double th : kThetas) {
    const double t = TanPowerThreshold(kKappa, kK, th);
    const double alpha = AlphaForThreshold(Family::kWeibull, t, kBeta);
    CurveData c{th, {}};
    std::vector<double> xs = d.fixed_levels;
    for (double f : d.factors) xs.push_back(f * t);
    for (double x : xs) {
      std::binomial_distribution<int> bin(
          d.trials, Psi(Family::kWeibull, x, alpha, kBeta, 0.5, kLapse));
      c.points.push_back({x, d.trials, bin(rng)});
    }
    curves.push_back(c);
  }
  return curves;
}

struct Tally {
  int n = 0;               // intervals computed
  int covered = 0;         // truth inside (an unbounded side covers)
  int unbounded = 0;       // with an unbounded side
  int missing = 0;         // not computed (e.g. BCa undefined)
  double log_width = 0.0;  // sum of log(hi / lo) over bounded ones
  int bounded = 0;
};

struct Point {
  int n = 0;
  double sum = 0.0, sum2 = 0.0;  // of (estimate - truth) / truth
};

struct Results {
  std::map<std::string, Tally> intervals;  // "quantity|kind"
  std::map<std::string, Point> points;     // "quantity|estimator"
};

void Count(Results* r, const std::string& q, const std::string& kind,
           const Interval* i, double truth) {
  Tally& t = r->intervals[q + "|" + kind];
  if (i == nullptr) {
    ++t.missing;
    return;
  }
  ++t.n;
  const bool lo_ok = !i->lo || *i->lo <= truth;
  const bool hi_ok = !i->hi || truth <= *i->hi;
  t.covered += lo_ok && hi_ok;
  if (!i->lo || !i->hi) {
    ++t.unbounded;
  } else if (*i->lo > 0 && *i->hi > 0) {
    t.log_width += std::log(*i->hi / *i->lo);
    ++t.bounded;
  }
}

void Estimate(Results* r, const std::string& q, const std::string& est,
              const relief::analysis::Estimate& e, double truth) {
  if (!e.value) return;
  Point& p = r->points[q + "|" + est];
  const double rel = (*e.value - truth) / truth;
  ++p.n;
  p.sum += rel;
  p.sum2 += rel * rel;
}

void Record(Results* r, const PsychometricSummary& s, const char* est,
            const std::vector<IntervalKind>& kinds, const char* suffix) {
  auto name = [&](IntervalKind k) {
    return std::string(IntervalKindName(k)) + suffix;
  };
  if (const ModelFit* ind = s.Find(ThetaModel::kIndependent)) {
    for (const CurveFit& c : ind->curves) {
      const double truth = TanPowerThreshold(kKappa, kK, *c.theta_deg);
      if (est) Estimate(r, "threshold", est, c.threshold, truth);
      for (IntervalKind k : kinds) {
        Count(r, "threshold", name(k), c.threshold.Find(k), truth);
      }
    }
  }
  if (const ModelFit* tan = s.Find(ThetaModel::kTanPower)) {
    if (!tan->fitted) return;
    if (est) {
      Estimate(r, "kappa", est, tan->kappa, kKappa);
      Estimate(r, "k", est, tan->k, kK);
    }
    for (IntervalKind k : kinds) {
      Count(r, "kappa", name(k), tan->kappa.Find(k), kKappa);
      Count(r, "k", name(k), tan->k.Find(k), kK);
    }
  }
}

// The fits of data set `i` of design `di`: parametric bootstrap with ML,
// nonparametric bootstrap, and MAP with posterior intervals.
Results FitSet(const Design& d, size_t di, int i, int boot) {
  std::mt19937_64 rng(1000003ULL * (di + 1) + i);
  const std::vector<CurveData> curves = Simulate(d, rng);
  PsychometricFitOptions o;
  o.family = Family::kWeibull;
  o.guess = {false, 0.5, 0.0, 0.5};
  o.lapse = {true, 0.0, 0.0, 0.06};
  o.models = {ThetaModel::kIndependent, ThetaModel::kTanPower};
  o.threads = 1;
  o.band_points = 2;
  o.seed = 7 + i;
  Results r;
  o.bootstrap = boot;
  const PsychometricSummary par = FitPsychometric(o, curves);
  Record(&r, par, "ml",
         {IntervalKind::kWald, IntervalKind::kProfile,
          IntervalKind::kPercentile, IntervalKind::kBca},
         "");
  o.bootstrap_kind = BootstrapKind::kNonparametric;
  o.profile = false;
  const PsychometricSummary np = FitPsychometric(o, curves);
  Record(&r, np, nullptr, {IntervalKind::kPercentile, IntervalKind::kBca},
         " (nonparametric)");
  o.bootstrap = 0;
  o.profile = true;
  o.prior = DefaultPrior();
  const PsychometricSummary map = FitPsychometric(o, curves);
  Record(&r, map, "map", {IntervalKind::kPosterior}, "");
  return r;
}

void Merge(const Results& r, Results* total) {
  for (const auto& [k, t] : r.intervals) {
    Tally& a = total->intervals[k];
    a.n += t.n;
    a.covered += t.covered;
    a.unbounded += t.unbounded;
    a.missing += t.missing;
    a.log_width += t.log_width;
    a.bounded += t.bounded;
  }
  for (const auto& [k, p] : r.points) {
    Point& a = total->points[k];
    a.n += p.n;
    a.sum += p.sum;
    a.sum2 += p.sum2;
  }
}

void PrintDesign(const Design& d, const Results& total) {
  std::printf("### %s\n\n", d.name.c_str());
  std::printf(
      "| quantity | estimator | n | bias | RMSE |\n|---|---|---|---|---|\n");
  for (const auto& [k, p] : total.points) {
    const std::string q = k.substr(0, k.find('|'));
    const std::string e = k.substr(k.find('|') + 1);
    const double bias = p.sum / p.n;
    std::printf("| %s | %s | %d | %+.1f %% | %.1f %% |\n", q.c_str(), e.c_str(),
                p.n, 100 * bias, 100 * std::sqrt(p.sum2 / p.n));
  }
  std::printf(
      "\n| quantity | interval | coverage | n | unbounded | not computed | "
      "geometric mean hi/lo |\n|---|---|---|---|---|---|---|\n");
  for (const auto& [k, t] : total.intervals) {
    const std::string q = k.substr(0, k.find('|'));
    const std::string kind = k.substr(k.find('|') + 1);
    std::printf("| %s | %s | %.3f | %d | %d | %d | %s |\n", q.c_str(),
                kind.c_str(), t.n ? static_cast<double>(t.covered) / t.n : 0.0,
                t.n, t.unbounded, t.missing,
                t.bounded && q != "k"
                    ? std::to_string(std::exp(t.log_width / t.bounded))
                          .substr(0, 5)
                          .c_str()
                    : "n/a");
  }
  std::printf("\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const int sets = argc > 1 ? std::atoi(argv[1]) : 200;
  const int boot = argc > 2 ? std::atoi(argv[2]) : 400;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 2;
  const std::vector<Design> designs = {
      {"protocol (6 levels x 10 trials)",
       10,
       {0.0, 0.01, 0.02, 0.04, 0.08, 0.16},
       {}},
      {"dense (7 levels x 20 trials)",
       20,
       {},
       {0.5, 0.7, 0.85, 1.0, 1.2, 1.45, 2.0}},
      {"dense (7 levels x 40 trials)",
       40,
       {},
       {0.5, 0.7, 0.85, 1.0, 1.2, 1.45, 2.0}},
  };
  const auto start = std::chrono::steady_clock::now();
  std::printf(
      "Coverage of 95 %% intervals; %d data sets per design, bootstrap B = "
      "%d; observer weibull kappa %g, k %g, beta %g, lapse %g, guess 0.5; "
      "fits weibull, guess 0.5, lapse free in [0, 0.06].\n\n",
      sets, boot, kKappa, kK, kBeta, kLapse);
  for (size_t di = 0; di < designs.size(); ++di) {
    const Design& d = designs[di];
    Results total;
    std::mutex mu;
    std::atomic<int> next{0};
    auto work = [&] {
      for (int i = next++; i < sets; i = next++) {
        const Results r = FitSet(d, di, i, boot);
        std::lock_guard<std::mutex> lock(mu);
        Merge(r, &total);
      }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(work);
    for (std::thread& t : pool) t.join();
    PrintDesign(d, total);
  }
  std::printf("(%.0f s)\n", std::chrono::duration<double>(
                                std::chrono::steady_clock::now() - start)
                                .count());
  return 0;
}
