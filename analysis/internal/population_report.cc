#include "population_report.h"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "relief/analysis/plots.h"
#include "relief/base/file.h"
#include "relief/base/format.h"

namespace relief::analysis::internal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A TSV cell: tabs and line breaks would break the table.
std::string Cell(std::string s) {
  for (char& c : s) {
    if (c == '\t' || c == '\n' || c == '\r') c = ' ';
  }
  return s.empty() ? "n/a" : s;
}

std::string Join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

std::string Html(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

json J(const std::optional<double>& v) {
  if (v && std::isfinite(*v)) return *v;
  return nullptr;
}

json J(const PopulationEstimate& e) {
  json j = {{"value", J(e.value)},
            {"se", J(e.se)},
            {"lo", J(e.lo)},
            {"hi", J(e.hi)},
            {"free", e.free}};
  if (!e.note.empty()) j["note"] = e.note;
  return j;
}

std::string Short(const std::optional<double>& v) {
  return v ? FormatSignificant(*v, 4) : std::string("n/a");
}

std::string Tag(const std::vector<std::string>& condition) {
  std::string s = "population";
  for (const std::string& c : condition) s += "_" + c;
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' &&
        c != '_') {
      c = '-';
    }
  }
  return s;
}

std::string ConditionText(const AnalysisSummary& s,
                          const std::vector<std::string>& condition) {
  std::string out;
  for (size_t i = 0; i < condition.size(); ++i) {
    out += (i ? ", " : "") + s.input.condition_columns[i] + " " + condition[i];
  }
  return out;
}

std::string IntervalName(const PopulationFit& f) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g%% profile likelihood",
                100 * f.options.ci_level);
  return f.options.profile_intervals ? buf : "none";
}

std::string Method(const PopulationFit& f) {
  std::ostringstream s;
  s << "threshold_i(θ) = κ_i·tan(θ)^(−k_i) with (log κ_i, k_i) "
    << (f.options.random_effects == RandomEffectsForm::kCorrelated
            ? "bivariate normal across observers (SDs and correlation free)"
            : "independent normals across observers (correlation fixed at 0)")
    << "; " << FamilyName(f.options.family) << " family, spread β "
    << (f.options.spread == PopulationSpread::kPerObserver
            ? "per observer (fixed effects)"
            : "shared by all observers")
    << ", guess and lapse shared; maximum marginal likelihood, the random "
       "effects integrated by adaptive Gauss-Hermite quadrature ("
    << f.options.quadrature_points << " × " << f.options.quadrature_points
    << " nodes an observer), maximised with Ceres (BFGS)";
  return s.str();
}

// The population's 100 * level % range of thresholds at theta: log
// threshold is normal with mean log kappa - k log tan(theta) and variance
// sd1^2 + lt^2 sd2^2 - 2 lt rho sd1 sd2.
void Range(const PopulationFit& f, double theta, double z, double* lo,
           double* hi) {
  const double lt = std::log(std::tan(theta * M_PI / 180.0));
  const double mu =
      std::log(f.kappa.value.value_or(1.0)) - f.k.value.value_or(0.0) * lt;
  const double s1 = f.sd_log_kappa.value.value_or(0.0);
  const double s2 = f.sd_k.value.value_or(0.0);
  const double rho = f.correlation.value.value_or(0.0);
  const double var =
      std::max(s1 * s1 + lt * lt * s2 * s2 - 2 * lt * rho * s1 * s2, 0.0);
  *lo = std::exp(mu - z * std::sqrt(var));
  *hi = std::exp(mu + z * std::sqrt(var));
}

}  // namespace

bool FitPopulations(const AnalysisOptions& options,
                    const PsychometricFitOptions& fit, AnalysisSummary* summary,
                    std::string* error) {
  if (!options.population) return true;
  if (summary->input.kind == InputKind::kPaired) {
    *error =
        "--model hierarchical: the population model needs psychometric data "
        "(trial logs or x, n, k tables); the input is paired comparisons";
    return false;
  }
  PopulationOptions po = *options.population;
  po.family = fit.family;
  po.guess = fit.guess;
  po.lapse = fit.lapse;
  po.ci_level = fit.ci_level;
  po.threads = fit.threads;
  if (!po.IsValid(error)) return false;
  if (fit.beta_binomial) {
    summary->warnings.push_back(
        "population model: binomial counts (--overdispersion applies to the "
        "per-observer fits only)");
  }
  std::vector<std::vector<std::string>> order;
  std::map<std::vector<std::string>, std::vector<ObserverCurves>> by;
  for (const CurveGroup& g : summary->input.groups) {
    if (!by.count(g.condition)) order.push_back(g.condition);
    by[g.condition].push_back({g.observer, g.curves});
  }
  for (const auto& condition : order) {
    Result<PopulationFit> r = FitPopulation(po, by[condition]);
    if (!r.ok()) {
      const std::string where = ConditionText(*summary, condition);
      *error = (where.empty() ? "" : where + ": ") + r.status().message();
      return false;
    }
    PopulationResult pr;
    pr.condition = condition;
    pr.fit = std::move(r).value();
    summary->population.push_back(std::move(pr));
  }
  return true;
}

namespace {

// population.tsv: one row per condition, the population estimates and the
// test of k.
std::string PopulationTsv(const AnalysisSummary& summary) {
  std::ostringstream f;
  std::vector<std::string> head = summary.input.condition_columns;
  for (const char* c : {"family", "random_effects", "spread",
                        "quadrature_points", "n_observers", "n_trials"}) {
    head.push_back(c);
  }
  const char* names[] = {"kappa",       "k",     "sd_log_kappa", "sd_k",
                         "correlation", "guess", "lapse",        "beta"};
  for (const char* e : names) {
    for (const char* suffix : {"", "_se", "_lo", "_hi"}) {
      head.push_back(std::string(e) + suffix);
    }
  }
  for (const char* c :
       {"interval", "loglik", "n_free_parameters", "aic", "quadrature_error",
        "lrt_k0", "lrt_statistic", "lrt_df", "lrt_p_chi2", "lrt_chi2_reliable",
        "loglik_null", "converged", "warnings"}) {
    head.push_back(c);
  }
  f << Join(head, "\t") << "\n";
  for (const PopulationResult& r : summary.population) {
    const PopulationFit& p = r.fit;
    std::vector<std::string> row;
    for (const std::string& v : r.condition) row.push_back(Cell(v));
    row.push_back(std::string(FamilyName(p.options.family)));
    row.push_back(std::string(RandomEffectsFormName(p.options.random_effects)));
    row.push_back(std::string(PopulationSpreadName(p.options.spread)));
    row.push_back(std::to_string(p.options.quadrature_points));
    row.push_back(std::to_string(p.n_observers));
    row.push_back(std::to_string(p.n_trials));
    for (const PopulationEstimate* e :
         {&p.kappa, &p.k, &p.sd_log_kappa, &p.sd_k, &p.correlation, &p.guess,
          &p.lapse, &p.beta}) {
      for (const auto& v : {e->value, e->se, e->lo, e->hi}) {
        row.push_back(FormatNumber(v));
      }
    }
    std::vector<std::string> warnings = p.warnings;
    for (const std::string& c : p.k_test.caveats) {
      warnings.push_back("k test: " + c);
    }
    for (const std::string& v :
         {Cell(IntervalName(p)), FormatNumber(p.loglik),
          std::to_string(p.num_free_parameters), FormatNumber(p.aic),
          FormatNumber(p.quadrature_error), FormatNumber(p.k_test.k0),
          FormatNumber(p.k_test.statistic), std::to_string(p.k_test.df),
          FormatNumber(p.k_test.p_value),
          std::string(p.k_test.chi2_reliable ? "1" : "0"),
          FormatNumber(p.k_test.loglik_null),
          std::string(p.converged ? "1" : "0"), Cell(Join(warnings, "; "))}) {
      row.push_back(v);
    }
    f << Join(row, "\t") << "\n";
  }
  return f.str();
}

// population_observers.tsv: one row per observer, condition and angle, the
// observer's conditional estimates (docs/ANALYSIS.md "Population model
// (hierarchical)").
std::string PopulationObserversTsv(const AnalysisSummary& summary) {
  std::ostringstream o;
  std::vector<std::string> oh = {"observer"};
  for (const std::string& c : summary.input.condition_columns) oh.push_back(c);
  for (const char* c :
       {"theta_deg", "threshold", "kappa", "kappa_lo", "kappa_hi",
        "log_kappa_sd", "k", "k_lo", "k_hi", "k_sd", "beta", "n", "warnings"}) {
    oh.push_back(c);
  }
  o << Join(oh, "\t") << "\n";
  for (const PopulationResult& r : summary.population) {
    for (const PopulationObserver& ob : r.fit.observers) {
      for (size_t a = 0; a < ob.theta_deg.size(); ++a) {
        std::vector<std::string> row = {Cell(ob.observer)};
        for (const std::string& v : r.condition) row.push_back(Cell(v));
        for (const std::string& v :
             {FormatNumber(ob.theta_deg[a]), FormatNumber(ob.threshold[a]),
              FormatNumber(ob.kappa.value), FormatNumber(ob.kappa.lo),
              FormatNumber(ob.kappa.hi), FormatNumber(ob.log_kappa_sd),
              FormatNumber(ob.k.value), FormatNumber(ob.k.lo),
              FormatNumber(ob.k.hi), FormatNumber(ob.k_sd),
              FormatNumber(ob.beta), std::to_string(ob.n_trials),
              Cell(Join(ob.warnings, "; "))}) {
          row.push_back(v);
        }
        o << Join(row, "\t") << "\n";
      }
    }
  }
  return o.str();
}

}  // namespace

bool WritePopulationTables(const AnalysisOptions& options,
                           AnalysisSummary* summary, std::string* error) {
  if (summary->population.empty()) return true;
  // Each table written whole through a checked atomic write.
  auto emit = [&](const std::string& name, const std::string& content) {
    const fs::path p = fs::path(options.out_dir) / name;
    const Status written = WriteFileAtomic(p.string(), content);
    if (!written.ok()) {
      *error = written.message();
      return false;
    }
    summary->files_written.push_back(name);
    return true;
  };
  if (!emit("population.tsv", PopulationTsv(*summary))) return false;
  return emit("population_observers.tsv", PopulationObserversTsv(*summary));
}

void WritePopulationPlots(const AnalysisOptions& options,
                          AnalysisSummary* summary) {
  if (!options.plots || summary->population.empty()) return;
  if (!PlottingAvailable()) return;  // the run's plots warn about it
  const std::string x_label =
      summary->input.kind == InputKind::kTrialLog
          ? (options.input.x_column == "s" ? std::string("s")
                                           : options.input.x_column)
          : std::string("x");
  for (PopulationResult& r : summary->population) {
    const PopulationFit& f = r.fit;
    const double z = boost::math::quantile(boost::math::normal(),
                                           0.5 + 0.5 * f.options.ci_level);
    PopulationPlot plot;
    plot.title = "population model";
    const std::string where = ConditionText(*summary, r.condition);
    if (!where.empty()) plot.title += ", " + where;
    plot.y_label = "threshold " + x_label + " (F = 0.5), log scale";
    plot.note =
        "dots: observers' per-angle fits; thin lines: their "
        "conditional (shrunken) curves; band: " +
        FormatSignificant(100 * f.options.ci_level, 3) + "% of observers";
    if (f.theta_deg.empty()) continue;
    const double lo = std::max(2.0, f.theta_deg.front() - 5);
    const double hi = std::min(88.0, f.theta_deg.back() + 5);
    std::vector<double> grid;
    for (int i = 0; i <= 100; ++i) grid.push_back(lo + (hi - lo) * i / 100);
    for (const PopulationObserver& ob : f.observers) {
      PopulationPlotObserver po;
      po.label = ob.observer;
      for (const GroupFit& g : summary->fits) {
        if (g.data.observer != ob.observer || g.data.condition != r.condition) {
          continue;
        }
        const ModelFit* m = g.fit.Find(ThetaModel::kIndependent);
        if (!m || !m->fitted) continue;
        for (const CurveFit& c : m->curves) {
          if (c.theta_deg && c.threshold.value) {
            po.theta_deg.push_back(*c.theta_deg);
            po.threshold.push_back(*c.threshold.value);
          }
        }
      }
      if (ob.kappa.value && ob.k.value) {
        for (double t : grid) {
          po.curve_theta_deg.push_back(t);
          po.curve_threshold.push_back(
              TanPowerThreshold(*ob.kappa.value, *ob.k.value, t));
        }
      }
      plot.observers.push_back(std::move(po));
    }
    if (f.kappa.value && f.k.value) {
      for (double t : grid) {
        plot.theta_deg.push_back(t);
        plot.threshold.push_back(
            TanPowerThreshold(*f.kappa.value, *f.k.value, t));
        double blo, bhi;
        Range(f, t, z, &blo, &bhi);
        plot.band_lo.push_back(blo);
        plot.band_hi.push_back(bhi);
      }
      plot.population_label = "population: κ = " + Short(f.kappa.value) +
                              ", k = " + Short(f.k.value);
      plot.band_label = "observers' range";
    }
    const std::string stem = Tag(r.condition);
    std::string error;
    if (!WritePopulationPlot(plot, (fs::path(options.out_dir) / stem).string(),
                             &error)) {
      summary->warnings.push_back("plot: " + error);
      continue;
    }
    r.plot = stem;
    summary->files_written.push_back(stem + ".png");
    summary->files_written.push_back(stem + ".svg");
  }
}

json PopulationJson(const AnalysisSummary& summary) {
  json out = json::array();
  for (const PopulationResult& r : summary.population) {
    const PopulationFit& f = r.fit;
    json cond = json::object();
    for (size_t i = 0; i < r.condition.size(); ++i) {
      cond[summary.input.condition_columns[i]] = r.condition[i];
    }
    json observers = json::array();
    for (const PopulationObserver& ob : f.observers) {
      json th = json::array();
      for (size_t a = 0; a < ob.theta_deg.size(); ++a) {
        th.push_back({{"theta_deg", ob.theta_deg[a]},
                      {"threshold", J(ob.threshold[a])}});
      }
      observers.push_back({{"observer", ob.observer},
                           {"kappa", J(ob.kappa)},
                           {"k", J(ob.k)},
                           {"log_kappa_sd", J(ob.log_kappa_sd)},
                           {"k_sd", J(ob.k_sd)},
                           {"beta", J(ob.beta)},
                           {"n", ob.n_trials},
                           {"thresholds", th},
                           {"warnings", ob.warnings}});
    }
    json thresholds = json::array();
    for (size_t a = 0; a < f.theta_deg.size(); ++a) {
      thresholds.push_back(
          {{"theta_deg", f.theta_deg[a]}, {"threshold", J(f.threshold[a])}});
    }
    json j = {
        {"condition", cond},
        {"model", Method(f)},
        {"family", FamilyName(f.options.family)},
        {"random_effects", RandomEffectsFormName(f.options.random_effects)},
        {"spread", PopulationSpreadName(f.options.spread)},
        {"quadrature_points", f.options.quadrature_points},
        {"intervals", IntervalName(f)},
        {"standard_errors",
         "observed information of the marginal likelihood (numerical "
         "Hessian), delta method for kappa, beta and the correlation"},
        {"observer_intervals",
         "conditional mean +- z conditional SD given the fitted population "
         "(log scale for kappa); they ignore the population's own "
         "uncertainty"},
        {"n_observers", f.n_observers},
        {"n_trials", f.n_trials},
        {"kappa", J(f.kappa)},
        {"k", J(f.k)},
        {"sd_log_kappa", J(f.sd_log_kappa)},
        {"sd_k", J(f.sd_k)},
        {"correlation", J(f.correlation)},
        {"guess", J(f.guess)},
        {"lapse", J(f.lapse)},
        {"loglik", J(f.loglik)},
        {"n_free_parameters", f.num_free_parameters},
        {"aic", J(f.aic)},
        {"quadrature_error", J(f.quadrature_error)},
        {"converged", f.converged},
        {"thresholds", thresholds},
        {"k_test",
         {{"k0", f.k_test.k0},
          {"lr_statistic", J(f.k_test.statistic)},
          {"df", f.k_test.df},
          {"p_value_chi2", J(f.k_test.p_value)},
          {"chi2_reliable", f.k_test.chi2_reliable},
          {"caveats", f.k_test.caveats},
          {"loglik_null", J(f.k_test.loglik_null)}}},
        {"observers", observers},
        {"warnings", f.warnings}};
    if (f.options.spread == PopulationSpread::kShared) j["beta"] = J(f.beta);
    out.push_back(j);
  }
  return out;
}

std::string PopulationHtml(const AnalysisSummary& summary) {
  std::ostringstream h;
  for (const PopulationResult& r : summary.population) {
    const PopulationFit& f = r.fit;
    const std::string where = ConditionText(summary, r.condition);
    h << "<h2>Population model (hierarchical tan-power)"
      << (where.empty() ? "" : ", " + Html(where)) << "</h2>\n<p>"
      << Html(Method(f)) << ". " << f.n_observers << " observers, "
      << f.n_trials << " trials. Intervals: " << Html(IntervalName(f))
      << "; ± is the standard error from the observed information.</p>\n";
    if (!r.plot.empty()) {
      h << "<p><img src=\"" << Html(r.plot) << ".png\" alt=\"" << Html(r.plot)
        << "\"></p>\n";
    }
    h << "<table><tr><th>quantity</th><th>estimate</th><th>SE</th>"
         "<th>interval</th><th>note</th></tr>\n";
    auto row = [&](const std::string& name, const PopulationEstimate& e) {
      h << "<tr><td>" << Html(name) << "</td><td>" << Short(e.value)
        << "</td><td>" << Short(e.se) << "</td><td>";
      if (e.lo || e.hi) {
        h << "[" << (e.lo ? Short(e.lo) : "open") << ", "
          << (e.hi ? Short(e.hi) : "open") << "]";
      }
      h << "</td><td class=\"w\">" << Html(e.note) << "</td></tr>\n";
    };
    row("κ (population median, threshold at 45°)", f.kappa);
    row("k (population mean)", f.k);
    row("between-observer SD of log κ", f.sd_log_kappa);
    row("between-observer SD of k", f.sd_k);
    row("correlation of log κ and k", f.correlation);
    row("guess rate", f.guess);
    row("lapse rate", f.lapse);
    if (f.options.spread == PopulationSpread::kShared)
      row("β (shared)", f.beta);
    h << "</table>\n<p>Log-likelihood " << FormatSignificant(f.loglik, 8)
      << " (marginal), " << f.num_free_parameters << " free parameters, AIC "
      << FormatSignificant(f.aic, 8) << "; quadrature error estimate "
      << FormatSignificant(f.quadrature_error, 2) << ".</p>\n";
    const PopulationTest& t = f.k_test;
    h << "<p>Likelihood-ratio test of k = " << FormatNumber(t.k0)
      << " at the population level: χ² = " << Short(t.statistic) << " (" << t.df
      << " df), p = " << Short(t.p_value) << " against χ²₁"
      << (t.chi2_reliable ? "." : " — <span class=\"w\">approximate:</span>")
      << "</p>\n";
    if (!t.caveats.empty()) {
      h << "<ul class=\"w\">";
      for (const std::string& c : t.caveats) h << "<li>" << Html(c) << "</li>";
      h << "</ul>\n";
    }
    h << "<table><tr><th>observer</th><th>κ (conditional)</th><th>k "
         "(conditional)</th><th>β</th><th>n</th><th>warnings</th></tr>\n";
    for (const PopulationObserver& ob : f.observers) {
      h << "<tr><td>" << Html(ob.observer) << "</td><td>"
        << Short(ob.kappa.value) << " [" << Short(ob.kappa.lo) << ", "
        << Short(ob.kappa.hi) << "]</td><td>" << Short(ob.k.value) << " ["
        << Short(ob.k.lo) << ", " << Short(ob.k.hi) << "]</td><td>"
        << Short(ob.beta) << "</td><td>" << ob.n_trials
        << "</td><td class=\"w\">" << Html(Join(ob.warnings, "; "))
        << "</td></tr>\n";
    }
    h << "</table>\n<p>Conditional estimates are the observers' "
         "empirical-Bayes values given the fitted population (shrunken "
         "towards it); their intervals ignore the population's own "
         "uncertainty.</p>\n";
    if (!f.warnings.empty()) {
      h << "<ul class=\"w\">";
      for (const std::string& w : f.warnings) h << "<li>" << Html(w) << "</li>";
      h << "</ul>\n";
    }
    h << "<p>Numbers to full precision: population.tsv, "
         "population_observers.tsv, fits.json (\"population\").</p>\n";
  }
  return h.str();
}

}  // namespace relief::analysis::internal
