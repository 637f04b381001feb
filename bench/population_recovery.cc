// relief_population_recovery: how well the population (hierarchical)
// tan-power model recovers known truth (docs/ANALYSIS.md "Population
// model").
//
// Each replicate draws a population of simulated observers,
//   (log kappa_i, k_i) ~ N((log kappa, k), [[sd1^2, r sd1 sd2], [., sd2^2]]),
// answers a method-of-constant-stimuli 2AFC design (Weibull, beta, guess
// 0.5, lapse) with binomial counts, and fits relief::analysis::
// FitPopulation. Prints, for kappa, k and the two between-observer SDs, the
// mean estimate, bias, RMSE (kappa on the log scale as well) and the
// coverage of the profile-likelihood intervals; the rejection rate of the
// chi^2 likelihood-ratio test of k = 1 (its size when the truth has k = 1);
// and the CPU time per fit. Replicate r uses the generator seeded by
// (seed, r), so results do not depend on the thread count.
//
//   relief_population_recovery --replicates 200 --observers 12 --trials 20
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "relief/analysis/population.h"
#include "relief/analysis/psychometric_function.h"

namespace relief::bench {
namespace {

namespace an = relief::analysis;

struct Config {
  int replicates = 100;
  int observers = 12;
  int trials = 20;  // per level and angle
  std::vector<double> theta = {20, 40, 60, 75};
  std::vector<double> levels = {0.004, 0.008, 0.016, 0.032,
                                0.064, 0.128, 0.256};
  double kappa = 0.05;
  double k = 1.0;
  double sd_log_kappa = 0.25;
  double sd_k = 0.2;
  double correlation = 0.0;
  double beta = 3.0;
  double sd_log_beta = 0.0;  // between-observer spread of log beta
  double lapse = 0.02;
  int quadrature = 7;
  std::string random_effects = "correlated";
  std::string spread = "shared";
  bool profile = true;
  bool verbose = false;
  int first = 0;  // index of the first replicate
  int threads = 0;
  std::uint64_t seed = 1;
};

struct Outcome {
  bool ok = false;
  std::string error;
  an::PopulationFit fit;
  double seconds = 0.0;
};

std::vector<an::ObserverCurves> Simulate(const Config& c,
                                         std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<an::ObserverCurves> data;
  for (int i = 0; i < c.observers; ++i) {
    const double z1 = normal(rng), z2 = normal(rng), z3 = normal(rng);
    const double log_kappa = std::log(c.kappa) + c.sd_log_kappa * z1;
    const double k =
        c.k + c.sd_k * (c.correlation * z1 +
                        std::sqrt(1 - c.correlation * c.correlation) * z2);
    const double beta = c.beta * std::exp(c.sd_log_beta * z3);
    an::ObserverCurves obs;
    char name[16];
    std::snprintf(name, sizeof name, "sim%02d", i + 1);
    obs.observer = name;
    for (double theta : c.theta) {
      an::CurveData curve;
      curve.theta_deg = theta;
      const double threshold =
          an::TanPowerThreshold(std::exp(log_kappa), k, theta);
      const double alpha =
          an::AlphaForThreshold(an::Family::kWeibull, threshold, beta);
      for (double x : c.levels) {
        const double p =
            an::Psi(an::Family::kWeibull, x, alpha, beta, 0.5, c.lapse);
        std::binomial_distribution<int> bin(c.trials, p);
        curve.points.push_back({x, c.trials, bin(rng)});
      }
      obs.curves.push_back(std::move(curve));
    }
    data.push_back(std::move(obs));
  }
  return data;
}

struct Stat {
  std::string name;
  double truth = 0.0;
  std::vector<double> values;
  int covered = 0, with_interval = 0, open = 0;
};

void Add(Stat* s, const an::PopulationEstimate& e, double value) {
  s->values.push_back(value);
  if (e.lo && e.hi) {
    ++s->with_interval;
    if (*e.lo <= s->truth && s->truth <= *e.hi) ++s->covered;
  } else {
    ++s->open;
    // An open end covers everything on its side.
    const bool lo_ok = !e.lo || *e.lo <= s->truth;
    const bool hi_ok = !e.hi || s->truth <= *e.hi;
    if (lo_ok && hi_ok) ++s->covered;
  }
}

void AddOptions(CLI::App* app, Config* c) {
  app->add_option("--replicates", c->replicates, "simulated data sets")
      ->capture_default_str();
  app->add_option("--observers", c->observers, "observers per data set")
      ->capture_default_str();
  app->add_option("--trials", c->trials, "trials per level and angle")
      ->capture_default_str();
  app->add_option("--theta", c->theta, "angles (degrees), comma-separated")
      ->delimiter(',');
  app->add_option("--levels", c->levels, "stimulus levels, comma-separated")
      ->delimiter(',');
  app->add_option("--kappa", c->kappa, "population kappa")
      ->capture_default_str();
  app->add_option("--k", c->k, "population k")->capture_default_str();
  app->add_option("--sd-log-kappa", c->sd_log_kappa, "SD of log kappa")
      ->capture_default_str();
  app->add_option("--sd-k", c->sd_k, "SD of k")->capture_default_str();
  app->add_option("--correlation", c->correlation, "of log kappa and k")
      ->capture_default_str();
  app->add_option("--beta", c->beta, "Weibull beta")->capture_default_str();
  app->add_option("--sd-log-beta", c->sd_log_beta,
                  "between-observer SD of log beta")
      ->capture_default_str();
  app->add_option("--lapse", c->lapse, "lapse rate")->capture_default_str();
  app->add_option("--quadrature-points", c->quadrature, "nodes per effect")
      ->capture_default_str();
  app->add_option("--random-effects", c->random_effects,
                  "correlated or independent")
      ->capture_default_str();
  app->add_option("--population-spread", c->spread, "shared or observer")
      ->capture_default_str();
  app->add_flag("!--no-profile", c->profile, "skip the profile intervals");
  app->add_flag("--verbose", c->verbose,
                "one line per replicate (estimates, intervals, warnings) on "
                "stderr");
  app->add_option("--first", c->first,
                  "index of the first replicate (to rerun one)")
      ->capture_default_str();
  app->add_option("--threads", c->threads, "replicates in parallel (0: all)")
      ->capture_default_str();
  app->add_option("--seed", c->seed, "seed")->capture_default_str();
}

// Fits every replicate, `threads` at a time; the wall time of all of them
// to *wall.
std::vector<Outcome> RunReplicates(const Config& c,
                                   const an::PopulationOptions& o, int threads,
                                   double* wall) {
  std::vector<Outcome> out(c.replicates);
  tbb::task_arena arena(threads);
  const auto t0 = std::chrono::steady_clock::now();
  arena.execute([&] {
    tbb::parallel_for(0, c.replicates, [&](int r) {
      std::seed_seq seq{static_cast<std::uint64_t>(c.seed),
                        static_cast<std::uint64_t>(r + c.first)};
      std::mt19937_64 rng(seq);
      const auto data = Simulate(c, rng);
      // CPU time of this thread: the fit runs on it alone (threads = 1),
      // and the figure does not depend on what else the machine runs.
      timespec a, b;
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &a);
      auto fit = an::FitPopulation(o, data);
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &b);
      out[r].seconds = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
      if (fit.ok()) {
        out[r].ok = true;
        out[r].fit = std::move(fit).value();
      } else {
        out[r].error = fit.status().message();
      }
    });
  });
  *wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
              .count();
  return out;
}

// The --verbose line of one replicate, on stderr.
void PrintReplicate(size_t index, const Outcome& r) {
  const an::PopulationFit& f = r.fit;
  auto e = [](const an::PopulationEstimate& x) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.4g [%.4g, %.4g]", x.value.value_or(NAN),
                  x.lo.value_or(NAN), x.hi.value_or(NAN));
    return std::string(buf);
  };
  std::string w;
  for (const std::string& x : f.warnings) w += " | " + x;
  std::fprintf(stderr,
               "replicate %zu: converged %d kappa %s k %s sd1 %s sd2 %s "
               "lrt %.3g cpu %.2fs%s\n",
               index, f.converged ? 1 : 0, e(f.kappa).c_str(), e(f.k).c_str(),
               e(f.sd_log_kappa).c_str(), e(f.sd_k).c_str(), f.k_test.statistic,
               r.seconds, w.c_str());
}

// What the replicates add up to.
struct Tally {
  Stat kappa, log_kappa, k, sd1, sd2;
  int ok = 0, converged = 0, rejected = 0, reliable = 0;
  double seconds = 0.0;
  std::vector<double> stats;  // the LRT statistics
};

Tally Count(const Config& c, const std::vector<Outcome>& out) {
  Tally t{{"kappa", c.kappa},
          {"log kappa", std::log(c.kappa)},
          {"k", c.k},
          {"SD log kappa", c.sd_log_kappa},
          {"SD k", c.sd_k}};
  for (size_t ri = 0; ri < out.size(); ++ri) {
    const Outcome& r = out[ri];
    if (c.verbose && r.ok) PrintReplicate(ri + c.first, r);
    if (!r.ok) {
      std::fprintf(stderr, "refused: %s\n", r.error.c_str());
      continue;
    }
    ++t.ok;
    const an::PopulationFit& f = r.fit;
    t.converged += f.converged ? 1 : 0;
    t.seconds += r.seconds;
    Add(&t.kappa, f.kappa, *f.kappa.value);
    an::PopulationEstimate lk = f.kappa;
    if (lk.lo) lk.lo = std::log(*lk.lo);
    if (lk.hi) lk.hi = std::log(*lk.hi);
    Add(&t.log_kappa, lk, std::log(*f.kappa.value));
    Add(&t.k, f.k, *f.k.value);
    Add(&t.sd1, f.sd_log_kappa, *f.sd_log_kappa.value);
    Add(&t.sd2, f.sd_k, *f.sd_k.value);
    t.rejected += f.k_test.p_value && *f.k_test.p_value < 0.05 ? 1 : 0;
    t.reliable += f.k_test.chi2_reliable ? 1 : 0;
    t.stats.push_back(f.k_test.statistic);
  }
  return t;
}

void PrintSummary(const Config& c, Tally t, double wall, int threads) {
  std::printf(
      "# %d replicates x %d observers x %zu angles x %zu levels x %d "
      "trials; kappa %g, k %g, SD log kappa %g, SD k %g, correlation %g, "
      "beta %g (SD log beta %g), lapse %g; fit: %s, spread %s, %d nodes, "
      "%s\n",
      c.replicates, c.observers, c.theta.size(), c.levels.size(), c.trials,
      c.kappa, c.k, c.sd_log_kappa, c.sd_k, c.correlation, c.beta,
      c.sd_log_beta, c.lapse, c.random_effects.c_str(), c.spread.c_str(),
      c.quadrature, c.profile ? "profile intervals" : "no intervals");
  std::printf("fitted %d, converged %d\n", t.ok, t.converged);
  std::printf(
      "| quantity | truth | mean | bias | RMSE | 95%% coverage | open ends "
      "|\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const Stat* s : {&t.kappa, &t.log_kappa, &t.k, &t.sd1, &t.sd2}) {
    double mean = 0, ss = 0;
    for (double v : s->values) mean += v;
    mean /= std::max<size_t>(1, s->values.size());
    for (double v : s->values) ss += (v - s->truth) * (v - s->truth);
    const double rmse = std::sqrt(ss / std::max<size_t>(1, s->values.size()));
    std::printf("| %s | %.4g | %.4g | %+.3g | %.3g | %.3f | %d |\n",
                s->name.c_str(), s->truth, mean, mean - s->truth, rmse,
                c.profile ? static_cast<double>(s->covered) /
                                std::max<size_t>(1, s->values.size())
                          : 0.0,
                s->open);
  }
  std::sort(t.stats.begin(), t.stats.end());
  const double median_stat =
      t.stats.empty() ? 0.0 : t.stats[t.stats.size() / 2];
  std::printf(
      "LRT of k = 1: rejected at 5%% in %d of %d (%.3f); median statistic "
      "%.3g; chi^2 reference flagged reliable in %d\n",
      t.rejected, t.ok, static_cast<double>(t.rejected) / std::max(1, t.ok),
      median_stat, t.reliable);
  std::printf(
      "time: %.3g s CPU per fit (one thread each), %.3g s wall on %d threads\n",
      t.seconds / std::max(1, t.ok), wall, threads);
}

int Main(int argc, char** argv) {
  Config c;
  CLI::App app{"Recovery of known truth by the population tan-power model"};
  AddOptions(&app, &c);
  CLI11_PARSE(app, argc, argv);
  const auto form = an::ParseRandomEffectsForm(c.random_effects);
  const auto spread = an::ParsePopulationSpread(c.spread);
  if (!form || !spread) {
    std::fprintf(stderr,
                 "--random-effects: correlated or independent; "
                 "--population-spread: shared or observer\n");
    return 2;
  }

  an::PopulationOptions o;
  o.family = an::Family::kWeibull;
  o.guess = {false, 0.5, 0.0, 0.5};
  o.lapse = {true, 0.0, 0.0, 0.06};
  o.random_effects = *form;
  o.spread = *spread;
  o.quadrature_points = c.quadrature;
  o.profile_intervals = c.profile;
  o.threads = 1;
  std::string why;
  if (!o.IsValid(&why)) {
    std::fprintf(stderr, "%s\n", why.c_str());
    return 2;
  }
  const int threads =
      c.threads > 0 ? c.threads : tbb::this_task_arena::max_concurrency();
  double wall = 0.0;
  const std::vector<Outcome> out = RunReplicates(c, o, threads, &wall);
  PrintSummary(c, Count(c, out), wall, threads);
  return 0;
}

}  // namespace
}  // namespace relief::bench

int main(int argc, char** argv) { return relief::bench::Main(argc, argv); }
