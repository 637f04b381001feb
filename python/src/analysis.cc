// `relief analyse` for Python: relief.analyse. The options are those of the
// command, checked with its messages; the result is the analysis summary as
// plain Python data (dicts, lists, numbers, None for undefined values),
// which python/relief/__init__.py wraps. Adding a field of the summary here
// is one line.
#include <pybind11/stl.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common.h"
#include "relief/analysis/analyse.h"
#include "relief/analysis/analyse_arguments.h"

namespace relief::python {

namespace {

namespace an = relief::analysis;

py::dict EstimateDict(const an::Estimate& e) {
  py::dict d;
  d["value"] = OptionalNumber(e.value);
  d["se"] = OptionalNumber(e.se);
  d["lo"] = OptionalNumber(e.lo);
  d["hi"] = OptionalNumber(e.hi);
  d["free"] = e.free;
  return d;
}

py::dict CurveDict(const an::CurveFit& c) {
  py::dict d;
  d["theta_deg"] = OptionalNumber(c.theta_deg);
  d["threshold"] = EstimateDict(c.threshold);
  d["slope"] = EstimateDict(c.slope);
  d["alpha"] = EstimateDict(c.alpha);
  d["beta"] = EstimateDict(c.beta);
  d["guess"] = EstimateDict(c.guess);
  d["lapse"] = EstimateDict(c.lapse);
  d["rho"] = EstimateDict(c.rho);
  py::dict at;
  for (const auto& [criterion, estimate] : c.thresholds_at) {
    at[py::float_(criterion)] = EstimateDict(estimate);
  }
  d["thresholds_at"] = at;
  d["loglik"] = c.loglik;
  d["deviance"] = c.deviance;
  d["n_trials"] = c.n_trials;
  d["n_levels"] = c.n_levels;
  py::dict band;
  band["x"] = c.band_x;
  band["psi"] = c.band_psi;
  band["lo"] = c.band_lo;
  band["hi"] = c.band_hi;
  d["band"] = band;
  d["warnings"] = StringList(c.warnings);
  return d;
}

py::dict ModelDict(const an::ModelFit& m) {
  py::dict d;
  d["model"] = std::string(an::ThetaModelName(m.model));
  d["fitted"] = m.fitted;
  d["converged"] = m.converged;
  py::list curves;
  for (const an::CurveFit& c : m.curves) curves.append(CurveDict(c));
  d["curves"] = curves;
  d["kappa"] = EstimateDict(m.kappa);
  d["k"] = EstimateDict(m.k);
  d["loglik"] = m.loglik;
  d["deviance"] = m.deviance;
  d["deviance_df"] = m.deviance_df;
  d["deviance_p_chi2"] = OptionalNumber(m.deviance_p_chi2);
  d["deviance_p_mc"] = OptionalNumber(m.deviance_p_mc);
  d["num_free_parameters"] = m.num_free_parameters;
  d["num_observations"] = m.num_observations;
  d["aic"] = m.aic;
  d["bootstrap_ok"] = m.bootstrap_ok;
  d["warnings"] = StringList(m.warnings);
  return d;
}

py::dict GroupFitDict(const an::GroupFit& g,
                      const std::vector<std::string>& condition_columns) {
  py::dict d;
  d["observer"] = g.data.observer;
  py::dict condition;
  for (size_t i = 0; i < g.data.condition.size(); ++i) {
    const std::string column = i < condition_columns.size()
                                   ? condition_columns[i]
                                   : "condition" + std::to_string(i + 1);
    condition[py::str(column)] = g.data.condition[i];
  }
  d["condition"] = condition;
  py::list data;
  for (const an::CurveData& curve : g.data.curves) {
    py::dict c;
    c["theta_deg"] = OptionalNumber(curve.theta_deg);
    std::vector<double> x;
    std::vector<int> n, k;
    for (const an::BinomialPoint& p : curve.points) {
      x.push_back(p.x);
      n.push_back(p.n);
      k.push_back(p.k);
    }
    c["x"] = x;
    c["n"] = n;
    c["k"] = k;
    data.append(c);
  }
  d["data"] = data;
  py::dict models;
  for (const an::ModelFit& m : g.fit.models) {
    models[py::str(std::string(an::ThetaModelName(m.model)))] = ModelDict(m);
  }
  d["models"] = models;
  py::list comparisons;
  for (const an::ModelComparison& c : g.fit.comparisons) {
    py::dict t;
    t["reduced"] = std::string(an::ThetaModelName(c.reduced));
    t["full"] = std::string(an::ThetaModelName(c.full));
    t["statistic"] = c.statistic;
    t["df"] = c.df;
    t["p_value"] = OptionalNumber(c.p_value);
    comparisons.append(t);
  }
  d["comparisons"] = comparisons;
  d["warnings"] = StringList(g.fit.warnings);
  return d;
}

py::dict ScalingDict(const an::ScalingResult& r) {
  py::dict d;
  d["method"] = std::string(an::ScalingMethodName(r.method));
  py::list items;
  for (const an::ScaleValue& v : r.items) {
    py::dict item;
    item["item"] = v.item;
    item["value"] = EstimateDict(v.value);
    item["comparisons"] = v.comparisons;
    items.append(item);
  }
  d["scale"] = items;
  d["loglik"] = r.loglik;
  d["deviance"] = r.deviance;
  d["deviance_df"] = r.deviance_df;
  d["deviance_p_chi2"] = OptionalNumber(r.deviance_p_chi2);
  d["deviance_p_mc"] = OptionalNumber(r.deviance_p_mc);
  d["converged"] = r.converged;
  d["bootstrap_ok"] = r.bootstrap_ok;
  d["warnings"] = StringList(r.warnings);
  return d;
}

py::dict SummaryDict(const an::AnalysisSummary& s) {
  py::dict d;
  d["input_kind"] = std::string(an::InputKindName(s.input.kind));
  py::list files;
  for (const auto& [path, kind] : s.input.files) {
    files.append(py::make_tuple(path, kind));
  }
  d["files"] = files;
  d["observers"] = StringList(s.input.observers);
  d["condition_columns"] = StringList(s.input.condition_columns);
  d["family"] = std::string(an::FamilyName(s.fit_options.family));
  py::list fits;
  for (const an::GroupFit& g : s.fits) {
    fits.append(GroupFitDict(g, s.input.condition_columns));
  }
  d["fits"] = fits;
  py::list group;
  for (const an::GroupStatistic& g : s.group) {
    py::dict row;
    row["model"] = std::string(an::ThetaModelName(g.model));
    row["condition"] = StringList(g.condition);
    row["theta_deg"] = OptionalNumber(g.theta_deg);
    row["quantity"] = g.quantity;
    row["n_observers"] = g.n_observers;
    row["mean"] = OptionalNumber(g.mean);
    row["sd"] = OptionalNumber(g.sd);
    row["sem"] = OptionalNumber(g.sem);
    group.append(row);
  }
  d["group"] = group;
  py::list scaling;
  for (const an::ScalingResult& r : s.scaling) scaling.append(ScalingDict(r));
  d["scaling"] = scaling;
  d["files_written"] = StringList(s.files_written);
  d["warnings"] = StringList(s.warnings);
  d["report"] = s.BriefReport();
  return d;
}

// `relief analyse INPUT... --out OUT` with the flags in `o` (keyed by the
// flag's name with underscores; only the flags given): the same checks,
// messages and files, through analysis::MakeAnalysisOptions.
py::dict Analyse(const std::vector<std::string>& inputs, const std::string& out,
                 const py::dict& o) {
  an::AnalyseArguments a;
  a.inputs = inputs;
  a.out = out;
  for (const auto& [key_handle, value] : o) {
    const std::string key = py::str(key_handle);
    if (key == "plots") {
      a.plots = value.cast<bool>();
      continue;
    }
    // The flag as typed: input_kind is --input-kind, models --model,
    // criteria --criterion.
    std::string flag = "--" + key;
    std::replace(flag.begin(), flag.end(), '_', '-');
    if (key == "models") flag = "--model";
    if (key == "criteria") flag = "--criterion";
    a.given.insert(flag);
    if (key == "input_kind")
      a.input_kind = value.cast<std::string>();
    else if (key == "x")
      a.x = value.cast<std::string>();
    else if (key == "by")
      a.by = value.cast<std::vector<std::string>>();
    else if (key == "response")
      a.response = value.cast<std::string>();
    else if (key == "correct")
      a.correct = value.cast<std::string>();
    else if (key == "observer")
      a.observer = value.cast<std::string>();
    else if (key == "theta")
      a.theta = value.cast<std::string>();
    else if (key == "max_input_mib")
      a.max_input_mib = value.cast<int>();
    else if (key == "family")
      a.family = value.cast<std::string>();
    else if (key == "guess")
      a.guess = value.cast<std::string>();
    else if (key == "lapse")
      a.lapse = value.cast<std::string>();
    else if (key == "guess_bounds")
      a.guess_bounds = value.cast<std::vector<double>>();
    else if (key == "lapse_bounds")
      a.lapse_bounds = value.cast<std::vector<double>>();
    else if (key == "models")
      a.models = value.cast<std::vector<std::string>>();
    else if (key == "overdispersion")
      a.overdispersion = value.cast<std::string>();
    else if (key == "prior")
      a.prior = value.cast<std::string>();
    else if (key == "intervals")
      a.intervals = value.cast<std::string>();
    else if (key == "bootstrap")
      a.bootstrap = value.cast<int>();
    else if (key == "bootstrap_kind")
      a.bootstrap_kind = value.cast<std::string>();
    else if (key == "seed")
      a.seed = value.cast<std::uint64_t>();
    else if (key == "threads")
      a.threads = value.cast<int>();
    else if (key == "ci")
      a.ci = value.cast<double>();
    else if (key == "criteria")
      a.criteria = value.cast<std::vector<double>>();
    else if (key == "scaling")
      a.scaling = value.cast<std::vector<std::string>>();
    else if (key == "random_effects")
      a.random_effects = value.cast<std::string>();
    else if (key == "population_spread")
      a.population_spread = value.cast<std::string>();
    else if (key == "quadrature_points")
      a.quadrature_points = value.cast<int>();
    else
      throw InputError("unknown option '" + key + "'");
  }
  Result<an::AnalysisOptions> options = an::MakeAnalysisOptions(a);
  if (!options.ok()) throw InputError(options.status().message());
  an::AnalysisSummary summary;
  Status status;
  {
    // Fits and bootstraps run without the GIL.
    py::gil_scoped_release release;
    status = an::RunAnalysis(*options, &summary);
  }
  if (!status.ok()) throw InputError(status.message());
  return SummaryDict(summary);
}

}  // namespace

void RegisterAnalysis(py::module_& m) {
  m.def("_analyse", &Analyse, py::arg("inputs"), py::arg("out"),
        py::arg("options"));
}

}  // namespace relief::python
