// The population model inside the whole-run analysis: fitting it per
// condition (called from analyse.cc) and its outputs (called from
// report.cc): population.tsv, population_observers.tsv, the "population"
// section of fits.json, its plot and its section of report.html
// (docs/ANALYSIS.md "Population model").
#ifndef RELIEF_ANALYSIS_INTERNAL_POPULATION_REPORT_H_
#define RELIEF_ANALYSIS_INTERNAL_POPULATION_REPORT_H_

#include <nlohmann/json.hpp>
#include <string>

#include "relief/analysis/analyse.h"

namespace relief::analysis::internal {

/// Fits options.population (if set) to every condition of
/// summary->input, with the family, rates, ci level and threads of `fit`.
/// False with a one-line `error` when the data cannot take the model (paired
/// comparisons, one observer, one angle, an angle outside (0, 90), ...).
bool FitPopulations(const AnalysisOptions& options,
                    const PsychometricFitOptions& fit, AnalysisSummary* summary,
                    std::string* error);

/// population.tsv and population_observers.tsv (nothing when no population
/// model was fitted); the names go to summary->files_written.
bool WritePopulationTables(const AnalysisOptions& options,
                           AnalysisSummary* summary, std::string* error);

/// population[_<condition>].png and .svg; a failed plot is a warning.
void WritePopulationPlots(const AnalysisOptions& options,
                          AnalysisSummary* summary);

/// The "population" array of fits.json.
nlohmann::json PopulationJson(const AnalysisSummary& summary);

/// The report's section (empty when no population model was fitted).
std::string PopulationHtml(const AnalysisSummary& summary);

}  // namespace relief::analysis::internal

#endif  // RELIEF_ANALYSIS_INTERNAL_POPULATION_REPORT_H_
