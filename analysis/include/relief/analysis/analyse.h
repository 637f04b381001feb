// `relief analyse` as a library call: read the inputs, fit every observer
// and condition, summarise across observers, scale paired comparisons, and
// write fits.tsv, fits.json, the other tables, the plots and report.html
// into the output folder (docs/ANALYSIS.md describes every file).
#ifndef RELIEF_ANALYSIS_ANALYSE_H_
#define RELIEF_ANALYSIS_ANALYSE_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "relief/analysis/data_input.h"
#include "relief/analysis/paired_scaling.h"
#include "relief/analysis/population.h"
#include "relief/analysis/psychometric_fit.h"
#include "relief/base/status.h"

namespace relief::analysis {

/// Where a report came from (written into fits.json and report.html).
struct Provenance {
  std::string software;      // e.g. "relief 0.4.0"
  std::string command_line;  // as typed, quoted where needed
  std::string started;       // ISO 8601, UTC
};

struct AnalysisOptions {
  std::vector<std::string> inputs;  // files or folders of trial logs
  std::string out_dir;              // created if missing
  InputOptions input;
  /// models, prior, bootstrap, seed, threads, ci level, criteria, ...
  /// (fit.family, fit.guess and fit.lapse are replaced by the three
  /// below).
  PsychometricFitOptions fit;
  /// nullopt: the default of the input kind: weibull for trial logs (s is
  /// a magnitude: a threshold that cannot be negative, and the family of
  /// `relief simulate`'s observers), normal for aggregated tables (probit
  /// regression with the default rates).
  std::optional<Family> family;
  /// nullopt: the default of the input kind. Trial logs ("which looks
  /// rougher" two-alternative forced choice): guess fixed at 0.5, lapse
  /// free in [0, 0.06]. Aggregated tables: guess and lapse fixed at 0 (plain
  /// probit/logit regression for the normal/logistic families).
  std::optional<RateOption> guess;
  std::optional<RateOption> lapse;
  std::vector<ScalingMethod> scaling = {ScalingMethod::kBradleyTerry,
                                        ScalingMethod::kThurstone};
  /// The caller set these explicitly: options that do nothing for the
  /// input read are then refused (scaling for psychometric data; family,
  /// models, prior, guess, lapse and criteria for paired comparisons).
  bool scaling_given = false;
  bool psychometric_given = false;
  bool plots = true;
  /// Checked between data sets, bootstrap replicates and profile points:
  /// once true the run stops, writes what it has and returns kCancelled.
  /// Not owned.
  const std::atomic<bool>* cancel = nullptr;
  /// Bootstrap progress: replicates done of the total over every data set
  /// and model; called from one thread at a time.
  std::function<void(int64_t done, int64_t total)> progress;
  Provenance provenance;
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
  /// Observers whose estimate entered the summary: converged, estimated
  /// (not fixed) and away from its bounds.
  int n_observers = 0;
  /// Observers left out: at a bound, not converged or undefined.
  int n_excluded = 0;
  /// Of those included, thresholds outside their tested levels.
  int n_outside_levels = 0;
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
  /// Input files and their SHA-256 (hex), in the order read.
  std::vector<std::pair<std::string, std::string>> input_hashes;
  /// Set when the run was cancelled: what is missing, in words.
  std::string cancelled;
  std::vector<std::string> warnings;
  /// A few lines for a terminal.
  std::string BriefReport() const;
};

/// Runs the whole analysis: reads, fits every data set (point estimates
/// first, then the bootstraps), summarises and writes the outputs.
/// kInvalidInput with a one-line message for bad input (unreadable or
/// malformed tables, invalid or pointless options); kIoError when an output
/// cannot be written; kCancelled when options.cancel stopped it, after
/// writing the outputs of what was computed (the summary says what is
/// missing). Data that are merely degenerate give warnings.
Status RunAnalysis(const AnalysisOptions& options, AnalysisSummary* summary);

/// Writes the tables, JSON, plots and report of a summary into out_dir
/// (kIoError naming the file on failure).
Status WriteAnalysisOutputs(const AnalysisOptions& options,
                            AnalysisSummary* summary);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_ANALYSE_H_
