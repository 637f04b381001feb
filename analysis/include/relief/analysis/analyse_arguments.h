// The options of `relief analyse` as words, the way the command line and
// the Python module take them, and the one function that checks them and
// turns them into AnalysisOptions (docs/ANALYSIS.md), so that both
// front ends accept, refuse and default exactly alike.
#ifndef RELIEF_ANALYSIS_ANALYSE_ARGUMENTS_H_
#define RELIEF_ANALYSIS_ANALYSE_ARGUMENTS_H_

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "relief/analysis/analyse.h"
#include "relief/base/status.h"

namespace relief::analysis {

/// One field per flag of `relief analyse`, with the command's defaults. An
/// empty string means "not given: the input kind's default" where the flag
/// has such a default (family, guess, lapse).
struct AnalyseArguments {
  std::vector<std::string> inputs;
  std::string out;
  std::string input_kind = "auto";
  std::string x = "s";
  std::vector<std::string> by;
  // Input column mapping and limits (docs/ANALYSIS.md "Inputs").
  std::string response;  // COL or COL=VALUE
  std::string correct;
  std::string observer;
  std::string theta = "theta_deg";
  int max_input_mib = 16;  // 1 to 1024
  std::string family;      // empty: weibull for trial logs, normal for tables
  std::string guess;       // VALUE or "free"; empty: the input kind's default
  std::string lapse;
  std::vector<double> guess_bounds = {0.0, 0.5};
  std::vector<double> lapse_bounds = {0.0, 0.06};
  /// independent, shared, tanpower, all, hierarchical (or population).
  std::vector<std::string> models = {"independent", "shared", "tanpower"};
  std::string overdispersion = "none";  // none or beta-binomial
  std::string prior = "none";           // none, default or a TOML file
  std::string intervals = "profile";    // profile or wald
  int bootstrap = 0;                    // 0 to 1,000,000
  std::string bootstrap_kind = "parametric";
  std::uint64_t seed = 1;
  int threads = 0;  // 0 to 1024; 0: every core
  double ci = 0.95;
  std::vector<double> criteria;
  std::vector<std::string> scaling = {"bradley-terry", "thurstone"};
  bool plots = true;
  // The population model (--model hierarchical); empty / -1: not given.
  std::string random_effects;
  std::string population_spread;
  int quadrature_points = -1;
  /// The flags given explicitly, spelled as on the command line
  /// ("--seed"): a flag that does nothing for the input or the other flags
  /// is refused rather than ignored.
  std::set<std::string> given;

  bool Given(const char* flag) const { return given.count(flag) > 0; }
};

/// The analysis options for `args`: every word parsed and checked, with a
/// one-line kInvalidInput naming the flag otherwise ("--family: unknown
/// family 'probit'"). Provenance, cancellation and progress are the
/// caller's to set.
Result<AnalysisOptions> MakeAnalysisOptions(const AnalyseArguments& args);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_ANALYSE_ARGUMENTS_H_
