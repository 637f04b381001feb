// `relief analyse` as a library call: read the inputs, fit every observer
// and condition, summarise across observers, scale paired comparisons, and
// write fits.tsv, fits.json, the other tables, the plots and report.html
// into the output folder (docs/ANALYSIS.md describes every file).
#ifndef RELIEF_ANALYSIS_ANALYSE_H_
#define RELIEF_ANALYSIS_ANALYSE_H_

#include <optional>
#include <string>
#include <vector>

#include "relief/analysis/data_input.h"
#include "relief/analysis/paired_scaling.h"
#include "relief/analysis/population.h"
#include "relief/analysis/psychometric_fit.h"

namespace relief::analysis {

struct AnalysisOptions {
  std::vector<std::string> inputs;  // files or folders of trial logs
  std::string out_dir;              // created if missing
  InputOptions input;
  /// family, models, bootstrap, seed, threads, ci level, criteria, ...
  /// (fit.guess and fit.lapse are replaced by the two below).
  PsychometricFitOptions fit;
  /// nullopt: the default of the input kind. Trial logs ("which looks
  /// rougher" two-alternative forced choice): guess fixed at 0.5, lapse
  /// free in [0, 0.06]. Aggregated tables: guess and lapse fixed at 0 (plain
  /// probit/logit regression for the normal/logistic families).
  std::optional<RateOption> guess;
  std::optional<RateOption> lapse;
  std::vector<ScalingMethod> scaling = {ScalingMethod::kBradleyTerry,
                                        ScalingMethod::kThurstone};
  bool plots = true;
  /// The population (hierarchical) tan-power model across observers, one
  /// fit per condition (docs/ANALYSIS.md "Population model"); nullopt: not
  /// fitted. Its family, guess, lapse, ci level and threads are those of
  /// `fit` as resolved for the input.
  std::optional<PopulationOptions> population;
  bool IsValid(std::string* why) const;
};

/// One observer under one condition: its data and its fits.
struct GroupFit {
  CurveGroup data;
  PsychometricSummary fit;
};

/// Mean and between-observer spread of one quantity across observers.
struct GroupStatistic {
  ThetaModel model = ThetaModel::kIndependent;
  std::vector<std::string> condition;
  std::optional<double> theta_deg;
  std::string quantity;  // threshold, slope, beta, lapse, kappa, k
  int n_observers = 0;
  std::optional<double> mean;
  std::optional<double> sd;   // between observers (n - 1 denominator)
  std::optional<double> sem;  // sd / sqrt(n)
};

/// The population model of one condition (the values of the condition
/// columns).
struct PopulationResult {
  std::vector<std::string> condition;
  PopulationFit fit;
  std::string plot;  // stem of its plot in out_dir; empty: none
};

struct AnalysisSummary {
  InputData input;
  PsychometricFitOptions fit_options;  // as used, defaults resolved
  std::vector<GroupFit> fits;
  std::vector<GroupStatistic> group;
  std::vector<ScalingResult> scaling;
  std::vector<PopulationResult> population;
  std::vector<std::string> files_written;  // relative to out_dir
  std::vector<std::string> warnings;
  /// A few lines for a terminal.
  std::string BriefReport() const;
};

/// Runs the whole analysis. Returns false with a one-line `error` for bad
/// input (unreadable or malformed tables, invalid options, an unwritable
/// output folder); data that are merely degenerate give warnings.
bool RunAnalysis(const AnalysisOptions& options, AnalysisSummary* summary,
                 std::string* error);

/// Writes the tables, JSON, plots and report of a summary into out_dir.
bool WriteAnalysisOutputs(const AnalysisOptions& options,
                          AnalysisSummary* summary, std::string* error);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_ANALYSE_H_
