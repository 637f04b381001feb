// `relief analyse` for Python: relief.analyse. The options are those of the
// command, checked with its messages; the result is the analysis summary as
// plain Python data (dicts, lists, numbers, None for undefined values),
// which python/relief/__init__.py wraps. Adding a field of the summary here
// is one line.
#include <pybind11/stl.h>

#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "common.h"
#include "relief/analysis/analyse.h"

namespace relief::python {

namespace {

namespace an = relief::analysis;

double ParseValue(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    throw InputError(flag + ": '" + text + "' is neither a number nor 'free'");
  }
  return v;
}

// As `relief analyse --guess/--lapse VALUE|free` with their bounds.
std::optional<an::RateOption> Rate(const std::string& flag,
                                   const std::optional<std::string>& text,
                                   const std::vector<double>& bounds) {
  if (bounds.size() != 2) {
    throw InputError(flag + "-bounds takes two values: LOWER,UPPER");
  }
  if (!text) return std::nullopt;
  an::RateOption r;
  r.lower = bounds[0];
  r.upper = bounds[1];
  if (*text == "free") {
    r.free = true;
    r.value = bounds[0];
  } else {
    r.value = ParseValue(flag, *text);
  }
  return r;
}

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

// `relief analyse INPUT... --out OUT` with the options of `options` (the
// command's flags, spelled with underscores); the same checks, messages and
// files.
py::dict Analyse(const std::vector<std::string>& inputs, const std::string& out,
                 const py::dict& o) {
  auto get = [&o](const char* key) -> py::object {
    return o.contains(key) ? py::object(o[key]) : py::object(py::none());
  };
  an::AnalysisOptions options;
  options.inputs = inputs;
  options.out_dir = out;
  const std::string input_kind = get("input_kind").cast<std::string>();
  const auto kind = an::ParseInputKind(input_kind);
  if (!kind)
    throw InputError("--input-kind: unknown kind '" + input_kind + "'");
  options.input.kind = *kind;
  options.input.x_column = get("x").cast<std::string>();
  options.input.by = get("by").cast<std::vector<std::string>>();
  // None: the input kind's default (weibull for trial logs, normal for
  // tables), as on the command line.
  if (const auto family_name =
          get("family").cast<std::optional<std::string>>()) {
    const auto family = an::ParseFamily(*family_name);
    if (!family) {
      throw InputError("--family: unknown family '" + *family_name + "'");
    }
    options.family = *family;
  }
  options.guess =
      Rate("--guess", get("guess").cast<std::optional<std::string>>(),
           get("guess_bounds").cast<std::vector<double>>());
  options.lapse =
      Rate("--lapse", get("lapse").cast<std::optional<std::string>>(),
           get("lapse_bounds").cast<std::vector<double>>());
  options.fit.models.clear();
  for (const std::string& m : get("models").cast<std::vector<std::string>>()) {
    if (m == "all") {
      options.fit.models = {an::ThetaModel::kIndependent,
                            an::ThetaModel::kShared, an::ThetaModel::kTanPower};
      continue;
    }
    const auto model = an::ParseThetaModel(m);
    if (!model) throw InputError("--model: unknown model '" + m + "'");
    options.fit.models.push_back(*model);
  }
  const std::string overdispersion = get("overdispersion").cast<std::string>();
  if (overdispersion != "none" && overdispersion != "beta-binomial") {
    throw InputError("--overdispersion: expected none or beta-binomial");
  }
  options.fit.beta_binomial = overdispersion == "beta-binomial";
  const int bootstrap = get("bootstrap").cast<int>();
  const int threads = get("threads").cast<int>();
  if (bootstrap < 0) {
    throw InputError("--bootstrap: Value " + std::to_string(bootstrap) +
                     " should not be negative");
  }
  if (threads < 0) {
    throw InputError("--threads: Value " + std::to_string(threads) +
                     " should not be negative");
  }
  options.fit.bootstrap = bootstrap;
  options.fit.seed = get("seed").cast<std::uint64_t>();
  options.fit.threads = threads;
  options.fit.ci_level = get("ci").cast<double>();
  options.fit.criteria = get("criteria").cast<std::vector<double>>();
  options.scaling.clear();
  for (const std::string& s : get("scaling").cast<std::vector<std::string>>()) {
    const auto method = an::ParseScalingMethod(s);
    if (!method) throw InputError("--scaling: unknown method '" + s + "'");
    options.scaling.push_back(*method);
  }
  options.plots = get("plots").cast<bool>();
  an::AnalysisSummary summary;
  Status status;
  {
    // Fits and bootstraps run without the GIL.
    py::gil_scoped_release release;
    status = an::RunAnalysis(options, &summary);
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
