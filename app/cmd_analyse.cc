// relief analyse INPUT... --out DIR (SPEC §5; docs/ANALYSIS.md).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "relief/analysis/analyse.h"

namespace relief::app {
namespace {

namespace an = relief::analysis;

struct AnalyseFlags {
  std::vector<std::string> inputs;
  std::string out;
  std::string input_kind = "auto";
  std::string x = "s";
  std::vector<std::string> by;
  std::string family = "normal";
  std::string guess;  // empty: the input kind's default
  std::string lapse;
  std::vector<double> guess_bounds = {0.0, 0.5};
  std::vector<double> lapse_bounds = {0.0, 0.06};
  std::vector<std::string> models = {"independent", "shared", "tanpower"};
  std::string overdispersion = "none";
  int bootstrap = 0;
  std::uint64_t seed = 1;
  int threads = 0;
  double ci = 0.95;
  std::vector<double> criteria;
  std::vector<std::string> scaling = {"bradley-terry", "thurstone"};
  bool no_plots = false;
  // The population model (--model hierarchical); empty / -1: not given.
  std::string random_effects;
  std::string population_spread;
  int quadrature_points = -1;
};

double ParseValue(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    throw UsageError(flag + ": '" + text + "' is neither a number nor 'free'");
  }
  return v;
}

std::optional<an::RateOption> Rate(const std::string& flag,
                                   const std::string& text,
                                   const std::vector<double>& bounds) {
  if (bounds.size() != 2) {
    throw UsageError(flag + "-bounds takes two values: LOWER,UPPER");
  }
  if (text.empty()) return std::nullopt;
  an::RateOption r;
  r.lower = bounds[0];
  r.upper = bounds[1];
  if (text == "free") {
    r.free = true;
    r.value = bounds[0];
  } else {
    r.value = ParseValue(flag, text);
  }
  return r;
}

int Run(const AnalyseFlags& f) {
  an::AnalysisOptions o;
  o.inputs = f.inputs;
  o.out_dir = f.out;
  const auto kind = an::ParseInputKind(f.input_kind);
  if (!kind)
    throw UsageError("--input-kind: unknown kind '" + f.input_kind + "'");
  o.input.kind = *kind;
  o.input.x_column = f.x;
  o.input.by = f.by;
  const auto family = an::ParseFamily(f.family);
  if (!family) throw UsageError("--family: unknown family '" + f.family + "'");
  o.fit.family = *family;
  o.guess = Rate("--guess", f.guess, f.guess_bounds);
  o.lapse = Rate("--lapse", f.lapse, f.lapse_bounds);
  // Free rates start inside their bounds; fixed ones keep the default
  // bounds for the IsValid check.
  o.fit.models.clear();
  for (const std::string& m : f.models) {
    if (m == "hierarchical" || m == "population") {
      o.population = an::PopulationOptions();
      continue;
    }
    if (m == "all") {
      o.fit.models = {an::ThetaModel::kIndependent, an::ThetaModel::kShared,
                      an::ThetaModel::kTanPower};
      continue;
    }
    const auto model = an::ParseThetaModel(m);
    if (!model) throw UsageError("--model: unknown model '" + m + "'");
    o.fit.models.push_back(*model);
  }
  // The population model: its flags, and the independent fits it plots
  // beside it when it is the only model asked for.
  if (o.population) {
    if (o.fit.models.empty()) o.fit.models = {an::ThetaModel::kIndependent};
    if (!f.random_effects.empty()) {
      const auto form = an::ParseRandomEffectsForm(f.random_effects);
      if (!form) {
        throw UsageError(
            "--random-effects: expected correlated or "
            "independent, not '" +
            f.random_effects + "'");
      }
      o.population->random_effects = *form;
    }
    if (!f.population_spread.empty()) {
      const auto spread = an::ParsePopulationSpread(f.population_spread);
      if (!spread) {
        throw UsageError(
            "--population-spread: expected observer or shared, "
            "not '" +
            f.population_spread + "'");
      }
      o.population->spread = *spread;
    }
    if (f.quadrature_points != -1) {
      o.population->quadrature_points = f.quadrature_points;
    }
  } else if (!f.random_effects.empty() || !f.population_spread.empty() ||
             f.quadrature_points != -1) {
    throw UsageError(
        "--random-effects, --population-spread and --quadrature-points "
        "belong to the population model: add --model hierarchical");
  }
  if (f.overdispersion != "none" && f.overdispersion != "beta-binomial") {
    throw UsageError("--overdispersion: expected none or beta-binomial");
  }
  o.fit.beta_binomial = f.overdispersion == "beta-binomial";
  o.fit.bootstrap = f.bootstrap;
  o.fit.seed = f.seed;
  o.fit.threads = f.threads;
  o.fit.ci_level = f.ci;
  o.fit.criteria = f.criteria;
  o.scaling.clear();
  for (const std::string& s : f.scaling) {
    const auto method = an::ParseScalingMethod(s);
    if (!method) throw UsageError("--scaling: unknown method '" + s + "'");
    o.scaling.push_back(*method);
  }
  o.plots = !f.no_plots;
  an::AnalysisSummary summary;
  std::string error;
  if (!an::RunAnalysis(o, &summary, &error)) throw UsageError(error);
  std::fputs(summary.BriefReport().c_str(), stdout);
  std::printf("wrote %zu files to %s\n", summary.files_written.size(),
              o.out_dir.c_str());
  return 0;
}

}  // namespace

Command AddAnalyseCommand(CLI::App& parent) {
  auto flags = std::make_shared<AnalyseFlags>();
  Command command;
  CLI::App* app = parent.add_subcommand(
      "analyse",
      "Psychometric fits across s and illumination angle, bootstrap, "
      "paired-comparison scaling, plots and a report (docs/ANALYSIS.md)");
  app->add_option("inputs", flags->inputs,
                  "trial logs (files or folders of *_beh.tsv), aggregated "
                  "tables (x, n, k) or paired tables (a, b, a_wins, b_wins)")
      ->required();
  app->add_option("--out", flags->out, "output folder")->required();
  app->add_option("--input-kind", flags->input_kind,
                  "auto (from the header), trials, aggregated or paired")
      ->capture_default_str();
  app->add_option("--x", flags->x, "trial logs: the stimulus column")
      ->capture_default_str();
  app->add_option("--by", flags->by,
                  "trial logs: extra condition columns (theta_deg is always "
                  "one), comma-separated")
      ->delimiter(',');
  app->add_option("--family", flags->family,
                  "normal, logistic, weibull or gumbel")
      ->capture_default_str();
  app->add_option("--guess", flags->guess,
                  "guess rate: VALUE or free (default: 0.5 for trial logs, 0 "
                  "for tables)");
  app->add_option("--guess-bounds", flags->guess_bounds,
                  "bounds of a free guess rate: LOWER,UPPER")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--lapse", flags->lapse,
                  "lapse rate: VALUE or free (default: free for trial logs, "
                  "0 for tables)");
  app->add_option("--lapse-bounds", flags->lapse_bounds,
                  "bounds of a free lapse rate: LOWER,UPPER")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--model", flags->models,
                  "models across angle: independent, shared, tanpower or all "
                  "(comma-separated); hierarchical (or population): the "
                  "tan-power law across observers with random effects on "
                  "log kappa and k (alone, it also fits independent)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--overdispersion", flags->overdispersion,
                  "none or beta-binomial")
      ->capture_default_str();
  app->add_option("--bootstrap", flags->bootstrap,
                  "parametric bootstrap replicates (0: none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app->add_option("--seed", flags->seed, "bootstrap seed")
      ->capture_default_str();
  app->add_option("--threads", flags->threads, "worker threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app->add_option("--ci", flags->ci, "interval level in (0, 1)")
      ->capture_default_str();
  app->add_option(
         "--criterion", flags->criteria,
         "extra thresholds: x where F = C, comma-separated C in (0, 1)")
      ->delimiter(',');
  app->add_option("--scaling", flags->scaling,
                  "paired comparisons: thurstone, bradley-terry "
                  "(comma-separated)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_flag("--no-plots", flags->no_plots, "write no plots");
  app->add_option("--random-effects", flags->random_effects,
                  "population model: correlated (bivariate normal log kappa "
                  "and k, the default) or independent");
  app->add_option("--population-spread", flags->population_spread,
                  "population model: shared (one spread, the default) or "
                  "observer (each its own)");
  app->add_option("--quadrature-points", flags->quadrature_points,
                  "population model: Gauss-Hermite nodes per random effect, "
                  "3 to 25 (default 7)");
  command.app = app;
  command.run = [flags]() { return Run(*flags); };
  return command;
}

}  // namespace relief::app
