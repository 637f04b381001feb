#include "relief/analysis/paired_scaling.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "internal/mle.h"
#include "internal/replicates.h"

namespace relief::analysis {
namespace {

// P(a beats b) for the pairs; parameter j is item j's scale value.
class PairModel : public internal::ProbabilityModel {
 public:
  PairModel(ScalingMethod method, int num_items)
      : method_(method), num_items_(num_items) {}
  void Add(int a, int b) {
    a_.push_back(a);
    b_.push_back(b);
  }
  int num_parameters() const override { return num_items_; }
  double Psi(const double* p, int i, double* grad) const override {
    const double d = p[a_[i]] - p[b_[i]];
    double psi;
    double dens;
    if (method_ == ScalingMethod::kThurstone) {
      psi = 0.5 * std::erfc(-d / M_SQRT2);
      dens = std::exp(-0.5 * d * d) / std::sqrt(2.0 * M_PI);
    } else {
      psi = d >= 0 ? 1.0 / (1.0 + std::exp(-d))
                   : std::exp(d) / (1.0 + std::exp(d));
      dens = psi * (1.0 - psi);
    }
    if (grad) {
      std::fill(grad, grad + num_items_, 0.0);
      grad[a_[i]] += dens;
      grad[b_[i]] -= dens;
    }
    return psi;
  }

 private:
  ScalingMethod method_;
  int num_items_;
  std::vector<int> a_, b_;
};

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

// The pairs with trials, by item index (items in order of first
// appearance), and each item's wins and losses.
struct Comparisons {
  std::vector<std::string> names;
  std::vector<int> ia, ib;
  std::vector<int64_t> n, k;
  std::vector<int> wins, losses;
};

// The comparisons of `pairs`; out->items named and counted, a warning for
// the rows left out.
Comparisons CollectPairs(const std::vector<PairCount>& pairs,
                         ScalingResult* out) {
  Comparisons c;
  std::map<std::string, int> index;
  auto item = [&](const std::string& name) {
    auto [it, inserted] = index.emplace(name, static_cast<int>(c.names.size()));
    if (inserted) c.names.push_back(name);
    return it->second;
  };
  int skipped = 0;
  for (const PairCount& pc : pairs) {
    const int a = item(pc.a);
    const int b = item(pc.b);
    if (a == b || pc.a_wins + pc.b_wins == 0) {
      ++skipped;
      continue;
    }
    c.ia.push_back(a);
    c.ib.push_back(b);
    c.n.push_back(pc.a_wins + pc.b_wins);
    c.k.push_back(pc.a_wins);
  }
  if (skipped > 0) {
    out->warnings.push_back(std::to_string(skipped) +
                            " rows with no trials or an item against itself "
                            "ignored");
  }
  const int m = static_cast<int>(c.names.size());
  out->items.resize(m);
  c.wins.assign(m, 0);
  c.losses.assign(m, 0);
  for (size_t i = 0; i < c.n.size(); ++i) {
    out->items[c.ia[i]].comparisons += c.n[i];
    out->items[c.ib[i]].comparisons += c.n[i];
    c.wins[c.ia[i]] += c.k[i];
    c.losses[c.ia[i]] += c.n[i] - c.k[i];
    c.wins[c.ib[i]] += c.n[i] - c.k[i];
    c.losses[c.ib[i]] += c.k[i];
  }
  for (int j = 0; j < m; ++j) out->items[j].item = c.names[j];
  return c;
}

// Which items the comparison graph connects to the first; a warning for
// each other one.
std::vector<char> ConnectedToFirst(const Comparisons& c, ScalingResult* out) {
  const int m = static_cast<int>(c.names.size());
  std::vector<int> parent(m);
  std::iota(parent.begin(), parent.end(), 0);
  for (size_t i = 0; i < c.n.size(); ++i) {
    parent[Find(parent, c.ia[i])] = Find(parent, c.ib[i]);
  }
  std::vector<char> connected(m, 0);
  for (int j = 0; j < m; ++j) connected[j] = Find(parent, j) == Find(parent, 0);
  for (int j = 0; j < m; ++j) {
    if (!connected[j]) {
      out->warnings.push_back("item " + c.names[j] + " is not connected to " +
                              c.names[0] +
                              " by comparisons: its scale value is not "
                              "identified");
    }
  }
  return connected;
}

// Items that never won or never lost run to the bound: warnings.
void WarnUnbounded(const Comparisons& c, const internal::MleResult& fit,
                   double bound, ScalingResult* out) {
  const int m = static_cast<int>(c.names.size());
  for (int j = 1; j < m; ++j) {
    if (c.wins[j] == 0 || c.losses[j] == 0 || fit.at_bound[j]) {
      out->warnings.push_back("item " + c.names[j] +
                              (c.wins[j] == 0     ? " never won"
                               : c.losses[j] == 0 ? " never lost"
                                                  : " at the bound") +
                              ": its scale value runs to the bound +-" +
                              std::to_string(static_cast<int>(bound)) +
                              " and has no standard error");
    }
  }
  if (c.wins[0] == 0 || c.losses[0] == 0) {
    out->warnings.push_back("the reference item " + c.names[0] +
                            (c.wins[0] == 0 ? " never won" : " never lost") +
                            ": the other values run to their bounds");
  }
}

// The scale values with their standard errors (where `use`), the
// log-likelihood and the deviance with its chi^2 p.
void SetScaleEstimates(const internal::MleProblem& problem,
                       const internal::MleResult& fit,
                       const std::vector<char>& use, ScalingResult* out) {
  const int m = static_cast<int>(use.size());
  std::vector<double> cov;
  const bool cov_ok = internal::Covariance(problem, fit.p, use, &cov);
  if (!cov_ok) {
    out->warnings.push_back(
        "observed information not positive definite: standard errors "
        "undefined");
  }
  for (int j = 0; j < m; ++j) {
    Estimate& e = out->items[j].value;
    e.value = fit.p[j];
    e.free = use[j] != 0;
    if (cov_ok && use[j] && cov[j * m + j] > 0)
      e.se = std::sqrt(cov[j * m + j]);
  }
  out->loglik = fit.loglik;
  out->deviance = std::max(
      0.0, 2.0 * (internal::SaturatedLogLikelihood(problem) - fit.loglik));
  out->deviance_df = static_cast<int>(problem.n.size()) - (m - 1);
  if (out->deviance_df > 0) {
    out->deviance_p_chi2 =
        internal::ChiSquaredSurvival(out->deviance, out->deviance_df);
  }
}

// The parametric bootstrap: percentile intervals of the values in `use`,
// the Monte-Carlo p of the deviance.
void BootstrapScale(const ScalingOptions& options,
                    const internal::MleProblem& problem, const PairModel& model,
                    const internal::MleResult& fit,
                    const std::vector<char>& use, ScalingResult* out) {
  const int m = static_cast<int>(use.size());
  struct Rep {
    bool ok = false;
    std::vector<double> p;
    double deviance = 0;
  };
  std::vector<Rep> reps(options.bootstrap);
  internal::ParallelFor(options.bootstrap, options.threads, [&](int b) {
    std::mt19937_64 rng(internal::ReplicateSeed(options.seed, 0x5ca1e, b));
    internal::MleProblem sim = problem;
    for (size_t i = 0; i < sim.n.size(); ++i) {
      std::binomial_distribution<int64_t> bin(
          sim.n[i], model.Psi(fit.p.data(), static_cast<int>(i), nullptr));
      sim.k[i] = bin(rng);
    }
    internal::MleResult r = internal::Maximize(sim, fit.p);
    reps[b].ok = r.converged;
    reps[b].p = r.p;
    reps[b].deviance = 2.0 * (internal::SaturatedLogLikelihood(sim) - r.loglik);
  });
  int ok = 0, exceed = 0;
  for (const Rep& r : reps) {
    ok += r.ok;
    exceed += r.ok && r.deviance >= out->deviance - 1e-9;
  }
  out->bootstrap_ok = ok;
  if (ok < options.bootstrap) {
    out->warnings.push_back(std::to_string(options.bootstrap - ok) +
                            " bootstrap refits did not converge");
  }
  if (ok == 0) return;
  out->deviance_p_mc = (1.0 + exceed) / (1.0 + ok);
  for (int j = 1; j < m; ++j) {
    if (!use[j]) continue;
    std::vector<double> v;
    for (const Rep& r : reps) {
      if (r.ok) v.push_back(r.p[j]);
    }
    const double a = 0.5 - 0.5 * options.ci_level;
    Estimate& e = out->items[j].value;
    e.lo = internal::Quantile(v, a);
    e.hi = internal::Quantile(v, 1 - a);
    e.interval = IntervalKind::kPercentile;
    e.intervals.push_back({IntervalKind::kPercentile, e.lo, e.hi});
  }
}

}  // namespace

std::string_view ScalingMethodName(ScalingMethod method) {
  return method == ScalingMethod::kThurstone ? "thurstone" : "bradley-terry";
}

std::optional<ScalingMethod> ParseScalingMethod(std::string_view name) {
  if (name == "thurstone") return ScalingMethod::kThurstone;
  if (name == "bradley-terry") return ScalingMethod::kBradleyTerry;
  return std::nullopt;
}

bool ScalingOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* s) {
    if (why) *why = s;
    return false;
  };
  if (bootstrap < 0) return fail("bootstrap must be >= 0");
  if (threads < 0) return fail("threads must be >= 0");
  if (!(ci_level > 0 && ci_level < 1))
    return fail("ci level must be in (0, 1)");
  return true;
}

ScalingResult FitScaling(const ScalingOptions& options,
                         const std::vector<PairCount>& pairs) {
  ScalingResult out;
  out.method = options.method;
  const Comparisons c = CollectPairs(pairs, &out);
  const int m = static_cast<int>(c.names.size());
  if (m < 2 || c.n.empty()) {
    out.warnings.push_back("fewer than two items with comparisons: no scale");
    if (m >= 1) out.items[0].value.value = 0.0;
    return out;
  }
  const std::vector<char> connected = ConnectedToFirst(c, &out);
  PairModel model(options.method, m);
  for (size_t i = 0; i < c.n.size(); ++i) model.Add(c.ia[i], c.ib[i]);
  internal::MleProblem problem;
  problem.model = &model;
  problem.n = c.n;
  problem.k = c.k;
  const double bound = options.method == ScalingMethod::kThurstone ? 5.0 : 15.0;
  problem.lower.assign(m, -bound);
  problem.upper.assign(m, bound);
  problem.fixed.assign(m, 0);
  problem.fixed[0] = 1;
  problem.lower[0] = problem.upper[0] = 0.0;
  std::vector<double> start(m, 0.0);
  internal::MleResult fit = internal::Maximize(problem, start);
  out.converged = fit.converged;
  if (!fit.converged)
    out.warnings.push_back("fit did not converge: " + fit.message);
  WarnUnbounded(c, fit, bound, &out);
  std::vector<char> use(m, 0);
  for (int j = 1; j < m; ++j) {
    use[j] =
        connected[j] && !fit.at_bound[j] && c.wins[j] > 0 && c.losses[j] > 0;
  }
  SetScaleEstimates(problem, fit, use, &out);
  if (options.bootstrap > 0) {
    BootstrapScale(options, problem, model, fit, use, &out);
  }
  return out;
}

}  // namespace relief::analysis
