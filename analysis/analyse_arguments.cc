#include "relief/analysis/analyse_arguments.h"

#include <cstdlib>
#include <optional>

#include "relief/analysis/prior.h"
#include "relief/base/format.h"

namespace relief::analysis {
namespace {

Status Refuse(const std::string& message) {
  return Status::InvalidInput(message);
}

Status InRange(const char* flag, int64_t value, int64_t lo, int64_t hi) {
  if (value >= lo && value <= hi) return Status::Ok();
  return Refuse(std::string(flag) + ": " + std::to_string(value) +
                " is outside [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "]");
}

// --guess / --lapse: VALUE, "free" or empty (the input kind's default),
// with their bounds; the bounds only with "free".
Result<std::optional<RateOption>> Rate(const std::string& flag,
                                       const std::string& text,
                                       const std::vector<double>& bounds,
                                       bool bounds_given) {
  if (bounds.size() != 2) {
    return Refuse(flag + "-bounds takes two values: LOWER,UPPER");
  }
  if (bounds_given && text != "free") {
    return Refuse(flag + "-bounds does nothing without " + flag + " free");
  }
  if (!(bounds[0] <= bounds[1])) {
    return Refuse(flag + "-bounds " + FormatShortest(bounds[0]) + "," +
                  FormatShortest(bounds[1]) + ": LOWER must not exceed UPPER");
  }
  if (text.empty()) return std::optional<RateOption>();
  RateOption r;
  r.lower = bounds[0];
  r.upper = bounds[1];
  if (text == "free") {
    r.free = true;
    r.value = bounds[0];
    return std::optional<RateOption>(r);
  }
  char* end = nullptr;
  r.value = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) {
    return Refuse(flag + ": '" + text + "' is neither a number nor 'free'");
  }
  return std::optional<RateOption>(r);
}

Status ApplyModels(const AnalyseArguments& a, AnalysisOptions* o) {
  o->fit.models.clear();
  for (const std::string& m : a.models) {
    if (m == "hierarchical" || m == "population") {
      o->population = PopulationOptions();
    } else if (m == "all") {
      o->fit.models = {ThetaModel::kIndependent, ThetaModel::kShared,
                       ThetaModel::kTanPower};
    } else if (const auto model = ParseThetaModel(m)) {
      o->fit.models.push_back(*model);
    } else {
      return Refuse("--model: unknown model '" + m + "'");
    }
  }
  const bool population_flags = !a.random_effects.empty() ||
                                !a.population_spread.empty() ||
                                a.quadrature_points != -1;
  if (!o->population) {
    if (!population_flags) return Status::Ok();
    return Refuse(
        "--random-effects, --population-spread and --quadrature-points "
        "belong to the population model: add --model hierarchical");
  }
  // The independent fits are plotted beside the population model when it
  // is the only model asked for.
  if (o->fit.models.empty()) o->fit.models = {ThetaModel::kIndependent};
  if (!a.random_effects.empty()) {
    const auto form = ParseRandomEffectsForm(a.random_effects);
    if (!form) {
      return Refuse(
          "--random-effects: expected correlated or independent, "
          "not '" +
          a.random_effects + "'");
    }
    o->population->random_effects = *form;
  }
  if (!a.population_spread.empty()) {
    const auto spread = ParsePopulationSpread(a.population_spread);
    if (!spread) {
      return Refuse("--population-spread: expected observer or shared, not '" +
                    a.population_spread + "'");
    }
    o->population->spread = *spread;
  }
  if (a.quadrature_points != -1) {
    o->population->quadrature_points = a.quadrature_points;
  }
  return Status::Ok();
}

}  // namespace

Result<AnalysisOptions> MakeAnalysisOptions(const AnalyseArguments& a) {
  AnalysisOptions o;
  o.inputs = a.inputs;
  o.out_dir = a.out;
  const auto kind = ParseInputKind(a.input_kind);
  if (!kind) return Refuse("--input-kind: unknown kind '" + a.input_kind + "'");
  o.input.kind = *kind;
  o.input.x_column = a.x;
  o.input.by = a.by;
  if (!a.response.empty()) {
    RELIEF_RETURN_IF_ERROR(ParseResponseMapping(a.response, &o.input));
  }
  o.input.correct_column = a.correct;
  o.input.observer_column = a.observer;
  o.input.theta_column = a.theta;
  RELIEF_RETURN_IF_ERROR(InRange("--max-input-mib", a.max_input_mib, 1, 1024));
  o.input.limits.max_file_bytes = int64_t{a.max_input_mib} << 20;
  if (!a.family.empty()) {
    const auto family = ParseFamily(a.family);
    if (!family) return Refuse("--family: unknown family '" + a.family + "'");
    o.family = *family;
  }
  RELIEF_ASSIGN_OR_RETURN(o.guess, Rate("--guess", a.guess, a.guess_bounds,
                                        a.Given("--guess-bounds")));
  RELIEF_ASSIGN_OR_RETURN(o.lapse, Rate("--lapse", a.lapse, a.lapse_bounds,
                                        a.Given("--lapse-bounds")));
  RELIEF_RETURN_IF_ERROR(ApplyModels(a, &o));
  if (a.overdispersion != "none" && a.overdispersion != "beta-binomial") {
    return Refuse("--overdispersion: expected none or beta-binomial");
  }
  o.fit.beta_binomial = a.overdispersion == "beta-binomial";
  Result<PriorOptions> prior = ParsePriorOption(a.prior);
  if (!prior.ok()) return Refuse("--prior: " + prior.status().message());
  o.fit.prior = *prior;
  if (a.intervals != "profile" && a.intervals != "wald") {
    return Refuse("--intervals: expected profile or wald");
  }
  o.fit.profile = a.intervals == "profile";
  RELIEF_RETURN_IF_ERROR(InRange("--bootstrap", a.bootstrap, 0, 1000000));
  RELIEF_RETURN_IF_ERROR(InRange("--threads", a.threads, 0, 1024));
  if (a.bootstrap == 0) {
    for (const char* flag : {"--seed", "--bootstrap-kind", "--threads"}) {
      if (a.Given(flag)) {
        return Refuse(std::string(flag) +
                      " does nothing without --bootstrap N (N > 0)");
      }
    }
  }
  const auto bootstrap_kind = ParseBootstrapKind(a.bootstrap_kind);
  if (!bootstrap_kind) {
    return Refuse("--bootstrap-kind: expected parametric or nonparametric");
  }
  o.fit.bootstrap = a.bootstrap;
  o.fit.bootstrap_kind = *bootstrap_kind;
  o.fit.seed = a.seed;
  o.fit.threads = a.threads;
  o.fit.ci_level = a.ci;
  o.fit.criteria = a.criteria;
  o.scaling.clear();
  for (const std::string& s : a.scaling) {
    const auto method = ParseScalingMethod(s);
    if (!method) return Refuse("--scaling: unknown method '" + s + "'");
    o.scaling.push_back(*method);
  }
  o.scaling_given = a.Given("--scaling");
  for (const char* flag :
       {"--family", "--model", "--prior", "--guess", "--lapse",
        "--guess-bounds", "--lapse-bounds", "--overdispersion", "--criterion",
        "--bootstrap-kind", "--intervals"}) {
    o.psychometric_given = o.psychometric_given || a.Given(flag);
  }
  o.plots = a.plots;
  return o;
}

}  // namespace relief::analysis
