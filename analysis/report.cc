// The output files of `relief analyse` (docs/ANALYSIS.md): TSV tables,
// fits.json, plots and report.html.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "internal/population_report.h"
#include "internal/replicates.h"
#include "relief/analysis/analyse.h"
#include "relief/analysis/plots.h"

namespace relief::analysis {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Num(double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string Num(const std::optional<double>& v) { return v ? Num(*v) : "n/a"; }
std::string Short(const std::optional<double>& v, const char* fmt = "%.4g") {
  if (!v || !std::isfinite(*v)) return "n/a";
  char buf[40];
  std::snprintf(buf, sizeof buf, fmt, *v);
  return buf;
}
json J(const std::optional<double>& v) {
  if (v && std::isfinite(*v)) return *v;
  return nullptr;
}
json J(double v) { return J(std::optional<double>(v)); }
json J(const Estimate& e) {
  return json{
      {"value", J(e.value)}, {"se", J(e.se)}, {"lo", J(e.lo)}, {"hi", J(e.hi)}};
}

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

std::string Tag(const GroupFit& g) {
  std::string s = g.data.observer;
  for (const std::string& c : g.data.condition) s += "_" + c;
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-') {
      c = '-';
    }
  }
  return s;
}

void EstimateCells(std::vector<std::string>* row, const Estimate& e) {
  row->push_back(Num(e.value));
  row->push_back(Num(e.se));
  row->push_back(Num(e.lo));
  row->push_back(Num(e.hi));
}

class Writer {
 public:
  Writer(const AnalysisOptions& o, AnalysisSummary* s) : o_(o), s_(s) {}

  bool Open(const std::string& name, std::ofstream* f, std::string* error) {
    const fs::path p = fs::path(o_.out_dir) / name;
    f->open(p);
    if (!*f) {
      *error = p.string() + ": cannot write the file";
      return false;
    }
    s_->files_written.push_back(name);
    return true;
  }

  std::vector<std::string> CriteriaNames() const {
    std::vector<std::string> out;
    for (double c : s_->fit_options.criteria) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "threshold_%g", c);
      out.push_back(buf);
    }
    return out;
  }

  bool FitsTsv(std::string* error) {
    std::ofstream f;
    if (!Open("fits.tsv", &f, error)) return false;
    std::vector<std::string> head = {"observer", "model"};
    for (const std::string& c : s_->input.condition_columns) head.push_back(c);
    head.push_back("theta_deg");
    head.push_back("family");
    std::vector<std::string> est = {"threshold", "slope", "alpha",
                                    "beta",      "guess", "lapse",
                                    "rho",       "kappa", "k"};
    for (const std::string& c : CriteriaNames()) est.push_back(c);
    for (const std::string& e : est) {
      for (const char* suffix : {"", "_se", "_lo", "_hi"}) {
        head.push_back(e + suffix);
      }
    }
    for (const char* c :
         {"loglik", "deviance", "n", "n_levels", "model_loglik",
          "model_deviance", "model_deviance_df", "deviance_p_chi2",
          "deviance_p_mc", "aic", "converged", "warnings"}) {
      head.push_back(c);
    }
    f << Join(head, "\t") << "\n";
    for (const GroupFit& g : s_->fits) {
      for (const ModelFit& m : g.fit.models) {
        if (!m.fitted) continue;
        for (const CurveFit& c : m.curves) {
          std::vector<std::string> row = {Cell(g.data.observer),
                                          std::string(ThetaModelName(m.model))};
          for (const std::string& v : g.data.condition) row.push_back(Cell(v));
          row.push_back(Num(c.theta_deg));
          row.push_back(std::string(FamilyName(s_->fit_options.family)));
          for (const Estimate* e :
               {&c.threshold, &c.slope, &c.alpha, &c.beta, &c.guess, &c.lapse,
                &c.rho, &m.kappa, &m.k}) {
            EstimateCells(&row, *e);
          }
          for (const auto& [crit, e] : c.thresholds_at) EstimateCells(&row, e);
          std::vector<std::string> warnings = c.warnings;
          warnings.insert(warnings.end(), m.warnings.begin(), m.warnings.end());
          for (const std::string& v :
               {Num(c.loglik), Num(c.deviance), std::to_string(c.n_trials),
                std::to_string(c.n_levels), Num(m.loglik), Num(m.deviance),
                std::to_string(m.deviance_df), Num(m.deviance_p_chi2),
                Num(m.deviance_p_mc), Num(m.aic),
                std::string(m.converged ? "1" : "0"),
                Cell(Join(warnings, "; "))}) {
            row.push_back(v);
          }
          f << Join(row, "\t") << "\n";
        }
      }
    }
    return true;
  }

  bool ModelsTsv(std::string* error) {
    std::ofstream f;
    if (!Open("models.tsv", &f, error)) return false;
    std::vector<std::string> head = {"observer"};
    for (const std::string& c : s_->input.condition_columns) head.push_back(c);
    for (const char* c : {"model",
                          "fitted",
                          "converged",
                          "n_free_parameters",
                          "n_observations",
                          "loglik",
                          "deviance",
                          "deviance_df",
                          "deviance_p_chi2",
                          "deviance_p_mc",
                          "aic",
                          "kappa",
                          "kappa_se",
                          "kappa_lo",
                          "kappa_hi",
                          "k",
                          "k_se",
                          "k_lo",
                          "k_hi",
                          "bootstrap_ok",
                          "warnings"}) {
      head.push_back(c);
    }
    f << Join(head, "\t") << "\n";
    for (const GroupFit& g : s_->fits) {
      for (const ModelFit& m : g.fit.models) {
        std::vector<std::string> row = {Cell(g.data.observer)};
        for (const std::string& v : g.data.condition) row.push_back(Cell(v));
        row.push_back(std::string(ThetaModelName(m.model)));
        row.push_back(m.fitted ? "1" : "0");
        row.push_back(m.converged ? "1" : "0");
        if (m.fitted) {
          for (const std::string& v :
               {std::to_string(m.num_free_parameters),
                std::to_string(m.num_observations), Num(m.loglik),
                Num(m.deviance), std::to_string(m.deviance_df),
                Num(m.deviance_p_chi2), Num(m.deviance_p_mc), Num(m.aic)}) {
            row.push_back(v);
          }
        } else {
          for (int i = 0; i < 8; ++i) row.push_back("n/a");
        }
        EstimateCells(&row, m.kappa);
        EstimateCells(&row, m.k);
        row.push_back(std::to_string(m.bootstrap_ok));
        row.push_back(Cell(Join(m.warnings, "; ")));
        f << Join(row, "\t") << "\n";
      }
    }
    std::ofstream t;
    if (!Open("tests.tsv", &t, error)) return false;
    std::vector<std::string> th = {"observer"};
    for (const std::string& c : s_->input.condition_columns) th.push_back(c);
    for (const char* c : {"reduced", "full", "lr_statistic", "df", "p_value",
                          "aic_reduced", "aic_full"}) {
      th.push_back(c);
    }
    t << Join(th, "\t") << "\n";
    for (const GroupFit& g : s_->fits) {
      for (const ModelComparison& c : g.fit.comparisons) {
        std::vector<std::string> row = {Cell(g.data.observer)};
        for (const std::string& v : g.data.condition) row.push_back(Cell(v));
        row.push_back(std::string(ThetaModelName(c.reduced)));
        row.push_back(std::string(ThetaModelName(c.full)));
        row.push_back(Num(c.statistic));
        row.push_back(std::to_string(c.df));
        row.push_back(Num(c.p_value));
        row.push_back(Num(g.fit.Find(c.reduced)->aic));
        row.push_back(Num(g.fit.Find(c.full)->aic));
        t << Join(row, "\t") << "\n";
      }
    }
    return true;
  }

  bool GroupTsv(std::string* error) {
    if (s_->group.empty()) return true;
    std::ofstream f;
    if (!Open("group.tsv", &f, error)) return false;
    std::vector<std::string> head = {"model"};
    for (const std::string& c : s_->input.condition_columns) head.push_back(c);
    for (const char* c :
         {"theta_deg", "quantity", "n_observers", "mean", "sd", "sem"}) {
      head.push_back(c);
    }
    f << Join(head, "\t") << "\n";
    for (const GroupStatistic& g : s_->group) {
      std::vector<std::string> row = {std::string(ThetaModelName(g.model))};
      for (const std::string& v : g.condition) row.push_back(Cell(v));
      row.push_back(Num(g.theta_deg));
      row.push_back(g.quantity);
      row.push_back(std::to_string(g.n_observers));
      row.push_back(Num(g.mean));
      row.push_back(Num(g.sd));
      row.push_back(Num(g.sem));
      f << Join(row, "\t") << "\n";
    }
    return true;
  }

  bool ScalingTsv(std::string* error) {
    if (s_->scaling.empty()) return true;
    std::ofstream f;
    if (!Open("scaling.tsv", &f, error)) return false;
    f << "method\titem\tvalue\tse\tlo\thi\tcomparisons\tloglik\tdeviance\t"
         "deviance_df\tdeviance_p_chi2\tdeviance_p_mc\tconverged\twarnings\n";
    for (const ScalingResult& r : s_->scaling) {
      for (const ScaleValue& v : r.items) {
        std::vector<std::string> row = {
            std::string(ScalingMethodName(r.method)), Cell(v.item)};
        EstimateCells(&row, v.value);
        for (const std::string& c :
             {std::to_string(v.comparisons), Num(r.loglik), Num(r.deviance),
              std::to_string(r.deviance_df), Num(r.deviance_p_chi2),
              Num(r.deviance_p_mc), std::string(r.converged ? "1" : "0"),
              Cell(Join(r.warnings, "; "))}) {
          row.push_back(c);
        }
        f << Join(row, "\t") << "\n";
      }
    }
    return true;
  }

  json CurveJson(const CurveFit& c) const {
    json j = {{"theta_deg", J(c.theta_deg)}, {"threshold", J(c.threshold)},
              {"slope", J(c.slope)},         {"alpha", J(c.alpha)},
              {"beta", J(c.beta)},           {"guess", J(c.guess)},
              {"lapse", J(c.lapse)},         {"loglik", J(c.loglik)},
              {"deviance", J(c.deviance)},   {"n", c.n_trials},
              {"n_levels", c.n_levels},      {"warnings", c.warnings}};
    if (s_->fit_options.beta_binomial) j["rho"] = J(c.rho);
    json at = json::array();
    for (const auto& [crit, e] : c.thresholds_at) {
      json x = J(e);
      x["criterion"] = crit;
      at.push_back(x);
    }
    j["thresholds_at"] = at;
    return j;
  }

  bool FitsJson(std::string* error) {
    const PsychometricFitOptions& fo = s_->fit_options;
    json root;
    json files = json::array();
    for (const auto& [path, kind] : s_->input.files) {
      files.push_back({{"path", path}, {"read_as", kind}});
    }
    auto rate = [](const RateOption& r) {
      return r.free
                 ? json{{"free", true}, {"lower", r.lower}, {"upper", r.upper}}
                 : json{{"free", false}, {"value", r.value}};
    };
    json models = json::array();
    for (ThetaModel m : fo.models) models.push_back(ThetaModelName(m));
    root["input"] = {{"kind", InputKindName(s_->input.kind)},
                     {"files", files},
                     {"observers", s_->input.observers},
                     {"condition_columns", s_->input.condition_columns},
                     {"x_column", s_->input.kind == InputKind::kTrialLog
                                      ? o_.input.x_column
                                      : std::string("x")}};
    root["options"] = {
        {"family", FamilyName(fo.family)},
        {"guess", rate(fo.guess)},
        {"lapse", rate(fo.lapse)},
        {"overdispersion", fo.beta_binomial ? "beta-binomial" : "none"},
        {"models", models},
        {"bootstrap", fo.bootstrap},
        {"seed", fo.seed},
        {"ci_level", fo.ci_level},
        {"criteria", fo.criteria},
        {"standard_errors",
         "observed Fisher information (numerical Hessian of "
         "the log-likelihood), delta method for derived "
         "quantities"},
        {"intervals", "parametric bootstrap, percentile"}};
    json fits = json::array();
    for (const GroupFit& g : s_->fits) {
      json cond = json::object();
      for (size_t i = 0; i < g.data.condition.size(); ++i) {
        cond[s_->input.condition_columns[i]] = g.data.condition[i];
      }
      json ms = json::array();
      for (const ModelFit& m : g.fit.models) {
        json mj = {{"model", ThetaModelName(m.model)},
                   {"fitted", m.fitted},
                   {"converged", m.converged},
                   {"warnings", m.warnings}};
        if (m.fitted) {
          mj["loglik"] = J(m.loglik);
          mj["deviance"] = J(m.deviance);
          mj["deviance_df"] = m.deviance_df;
          mj["deviance_p_chi2"] = J(m.deviance_p_chi2);
          mj["deviance_p_mc"] = J(m.deviance_p_mc);
          mj["aic"] = J(m.aic);
          mj["n_free_parameters"] = m.num_free_parameters;
          mj["n_observations"] = m.num_observations;
          mj["bootstrap_ok"] = m.bootstrap_ok;
          if (m.model == ThetaModel::kTanPower) {
            mj["kappa"] = J(m.kappa);
            mj["k"] = J(m.k);
          }
          json cs = json::array();
          for (const CurveFit& c : m.curves) cs.push_back(CurveJson(c));
          mj["curves"] = cs;
        }
        ms.push_back(mj);
      }
      json tests = json::array();
      for (const ModelComparison& c : g.fit.comparisons) {
        tests.push_back({{"reduced", ThetaModelName(c.reduced)},
                         {"full", ThetaModelName(c.full)},
                         {"lr_statistic", J(c.statistic)},
                         {"df", c.df},
                         {"p_value", J(c.p_value)}});
      }
      fits.push_back({{"observer", g.data.observer},
                      {"condition", cond},
                      {"models", ms},
                      {"tests", tests},
                      {"warnings", g.fit.warnings}});
    }
    root["fits"] = fits;
    json group = json::array();
    for (const GroupStatistic& g : s_->group) {
      group.push_back({{"model", ThetaModelName(g.model)},
                       {"condition", g.condition},
                       {"theta_deg", J(g.theta_deg)},
                       {"quantity", g.quantity},
                       {"n_observers", g.n_observers},
                       {"mean", J(g.mean)},
                       {"sd", J(g.sd)},
                       {"sem", J(g.sem)}});
    }
    root["group"] = group;
    json scaling = json::array();
    for (const ScalingResult& r : s_->scaling) {
      json items = json::array();
      for (const ScaleValue& v : r.items) {
        json x = J(v.value);
        x["item"] = v.item;
        x["comparisons"] = v.comparisons;
        items.push_back(x);
      }
      scaling.push_back(
          {{"method", ScalingMethodName(r.method)},
           {"scale", r.method == ScalingMethod::kBradleyTerry
                         ? "natural log of the Bradley-Terry ability"
                         : "Thurstone Case V, unit = SD of a difference"},
           {"items", items},
           {"loglik", J(r.loglik)},
           {"deviance", J(r.deviance)},
           {"deviance_df", r.deviance_df},
           {"deviance_p_chi2", J(r.deviance_p_chi2)},
           {"deviance_p_mc", J(r.deviance_p_mc)},
           {"converged", r.converged},
           {"bootstrap_ok", r.bootstrap_ok},
           {"warnings", r.warnings}});
    }
    root["scaling"] = scaling;
    if (!s_->population.empty()) {
      root["population"] = internal::PopulationJson(*s_);
    }
    root["warnings"] = s_->warnings;
    std::ofstream f;
    if (!Open("fits.json", &f, error)) return false;
    f << root.dump(2) << "\n";
    return true;
  }

  std::string XLabel() const {
    if (s_->input.kind != InputKind::kTrialLog) return "x";
    if (o_.input.x_column == "s") return "s (2.5D magnitude)";
    return o_.input.x_column;
  }

  std::string BandNote(const ModelFit& m) const {
    const PsychometricFitOptions& fo = s_->fit_options;
    char buf[200];
    if (m.bootstrap_ok > 0) {
      std::snprintf(buf, sizeof buf,
                    "%s model, %s; %.0f%% pointwise bootstrap band "
                    "(%d replicates); dot area ~ trials",
                    std::string(ThetaModelName(m.model)).c_str(),
                    std::string(FamilyName(fo.family)).c_str(),
                    100 * fo.ci_level, m.bootstrap_ok);
    } else {
      std::snprintf(buf, sizeof buf,
                    "%s model, %s; %.0f%% pointwise Wald band (observed "
                    "information); dot area ~ trials",
                    std::string(ThetaModelName(m.model)).c_str(),
                    std::string(FamilyName(fo.family)).c_str(),
                    100 * fo.ci_level);
    }
    return buf;
  }

  // Plots of one group; their stems (without extension).
  std::vector<std::string> GroupPlots(const GroupFit& g, std::string* error) {
    std::vector<std::string> stems;
    const ModelFit* shown = g.fit.Find(ThetaModel::kIndependent);
    if (!shown || !shown->fitted) {
      for (const ModelFit& m : g.fit.models) {
        if (m.fitted) {
          shown = &m;
          break;
        }
      }
    }
    if (!shown || !shown->fitted) return stems;
    std::string title = "observer " + g.data.observer;
    for (size_t i = 0; i < g.data.condition.size(); ++i) {
      title +=
          ", " + s_->input.condition_columns[i] + " " + g.data.condition[i];
    }
    CurvePlot cp;
    cp.title = title;
    cp.x_label = XLabel();
    cp.note = BandNote(*shown);
    for (const CurveFit& c : shown->curves) {
      CurveSeries s;
      s.label = c.theta_deg ? "θ = " + Short(c.theta_deg, "%g") + "°"
                            : std::string("all trials");
      for (const CurveData& d : g.data.curves) {
        if (d.theta_deg != c.theta_deg) continue;
        for (const BinomialPoint& p : d.points) {
          if (p.n == 0) continue;
          s.x.push_back(p.x);
          s.proportion.push_back(static_cast<double>(p.k) / p.n);
          s.n.push_back(p.n);
        }
      }
      s.fit_x = c.band_x;
      s.fit_y = c.band_psi;
      s.band_lo = c.band_lo;
      s.band_hi = c.band_hi;
      cp.series.push_back(std::move(s));
    }
    const std::string stem = "curves_" + Tag(g);
    if (!WriteCurvePlot(cp, (fs::path(o_.out_dir) / stem).string(), error)) {
      return {};
    }
    stems.push_back(stem);
    // Threshold against angle.
    const ModelFit* ind = g.fit.Find(ThetaModel::kIndependent);
    if (s_->input.has_theta && ind && ind->fitted && ind->curves.size() >= 2) {
      ThresholdPlot tp;
      tp.title = title;
      tp.y_label = "threshold " + XLabel() + " (F = 0.5)";
      const double z =
          internal::NormalQuantile(0.5 + 0.5 * s_->fit_options.ci_level);
      for (const CurveFit& c : ind->curves) {
        if (!c.theta_deg || !c.threshold.value) continue;
        tp.theta_deg.push_back(*c.theta_deg);
        tp.threshold.push_back(*c.threshold.value);
        std::optional<double> lo = c.threshold.lo, hi = c.threshold.hi;
        if (!lo && c.threshold.se) {
          lo = *c.threshold.value - z * *c.threshold.se;
          hi = *c.threshold.value + z * *c.threshold.se;
        }
        tp.lo.push_back(lo);
        tp.hi.push_back(hi);
      }
      tp.note = ind->bootstrap_ok > 0
                    ? "bars: bootstrap percentile intervals"
                    : "bars: Wald intervals (observed information); a bar "
                      "cut at the frame runs beyond it";
      const ModelFit* tan = g.fit.Find(ThetaModel::kTanPower);
      if (tan && tan->fitted && tan->kappa.value && tan->k.value) {
        double lo = 90, hi = 0;
        for (double t : tp.theta_deg) {
          lo = std::min(lo, t);
          hi = std::max(hi, t);
        }
        lo = std::max(lo - 5, 2.0);
        hi = std::min(hi + 5, 88.0);
        for (int i = 0; i <= 100; ++i) {
          const double th = lo + (hi - lo) * i / 100;
          tp.fit_theta_deg.push_back(th);
          tp.fit_threshold.push_back(
              TanPowerThreshold(*tan->kappa.value, *tan->k.value, th));
        }
        tp.fit_label = "tan-power: κ = " + Short(tan->kappa.value) +
                       ", k = " + Short(tan->k.value, "%.3g");
      }
      const std::string tstem = "thresholds_" + Tag(g);
      if (!WriteThresholdPlot(tp, (fs::path(o_.out_dir) / tstem).string(),
                              error)) {
        return {};
      }
      stems.push_back(tstem);
    }
    return stems;
  }

  std::string ScalePlotFor(const ScalingResult& r, std::string* error) {
    ScalePlot sp;
    const bool bt = r.method == ScalingMethod::kBradleyTerry;
    sp.title = bt ? "Bradley-Terry scale" : "Thurstone Case V scale";
    sp.y_label = bt ? "log ability (first item = 0)"
                    : "scale value, SD of a difference (first item = 0)";
    const double z =
        internal::NormalQuantile(0.5 + 0.5 * s_->fit_options.ci_level);
    bool boot = r.bootstrap_ok > 0;
    sp.note = boot ? "bars: bootstrap percentile intervals"
                   : "bars: Wald intervals (observed information); a bar "
                     "cut at the frame runs beyond it";
    for (const ScaleValue& v : r.items) {
      sp.items.push_back(v.item);
      sp.value.push_back(v.value.value.value_or(0.0));
      std::optional<double> lo = v.value.lo, hi = v.value.hi;
      if (!lo && v.value.se && v.value.value) {
        lo = *v.value.value - z * *v.value.se;
        hi = *v.value.value + z * *v.value.se;
      }
      sp.lo.push_back(lo);
      sp.hi.push_back(hi);
    }
    const std::string stem =
        "scale_" + std::string(ScalingMethodName(r.method));
    if (!WriteScalePlot(sp, (fs::path(o_.out_dir) / stem).string(), error)) {
      return "";
    }
    return stem;
  }

  bool Plots(std::vector<std::vector<std::string>>* group_stems,
             std::vector<std::string>* scale_stems) {
    if (!o_.plots) return true;
    if (!PlottingAvailable()) {
      s_->warnings.push_back(
          "plots skipped: PLplot's cairo devices are missing");
      return true;
    }
    for (const GroupFit& g : s_->fits) {
      std::string error;
      group_stems->push_back(GroupPlots(g, &error));
      if (!error.empty()) s_->warnings.push_back("plot: " + error);
      for (const std::string& st : group_stems->back()) {
        s_->files_written.push_back(st + ".png");
        s_->files_written.push_back(st + ".svg");
      }
    }
    for (const ScalingResult& r : s_->scaling) {
      std::string error;
      const std::string st = ScalePlotFor(r, &error);
      scale_stems->push_back(st);
      if (!error.empty()) s_->warnings.push_back("plot: " + error);
      if (!st.empty()) {
        s_->files_written.push_back(st + ".png");
        s_->files_written.push_back(st + ".svg");
      }
    }
    return true;
  }

  static std::string Est(const Estimate& e) {
    std::string s = Short(e.value);
    if (e.se) s += " ± " + Short(e.se, "%.2g");
    if (e.lo && e.hi) s += " [" + Short(e.lo) + ", " + Short(e.hi) + "]";
    return s;
  }

  bool ReportHtml(const std::vector<std::vector<std::string>>& group_stems,
                  const std::vector<std::string>& scale_stems,
                  std::string* error) {
    std::ofstream f;
    if (!Open("report.html", &f, error)) return false;
    const PsychometricFitOptions& fo = s_->fit_options;
    f << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>relief "
         "analyse</title>\n<style>body{font-family:sans-serif;max-width:"
         "1100px;margin:auto}table{border-collapse:collapse;font-size:90%}"
         "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}"
         "th{background:#eee}img{max-width:100%}.w{color:#a40}</style>"
         "</head><body>\n<h1>relief analyse</h1>\n<h2>Input</h2>\n<p>Input "
         "kind: <b>"
      << InputKindName(s_->input.kind) << "</b> ("
      << (o_.input.kind == InputKind::kAuto ? "detected from the headers"
                                            : "forced by --input-kind")
      << ").</p>\n<ul>";
    for (const auto& [path, kind] : s_->input.files) {
      f << "<li>" << Html(path) << ": " << Html(kind) << "</li>";
    }
    f << "</ul>\n";
    if (s_->input.kind != InputKind::kPaired) {
      auto rate = [](const RateOption& r) {
        return r.free ? "free in [" + Short(r.lower, "%g") + ", " +
                            Short(r.upper, "%g") + "]"
                      : "fixed at " + Short(r.value, "%g");
      };
      f << "<p>Family <b>" << FamilyName(fo.family) << "</b>; guess rate "
        << rate(fo.guess) << "; lapse rate " << rate(fo.lapse)
        << "; overdispersion "
        << (fo.beta_binomial ? "beta-binomial" : "none (binomial)")
        << "; bootstrap " << fo.bootstrap << " replicates (seed " << fo.seed
        << "). Standard errors (±) from the observed Fisher information; "
           "intervals [lo, hi] are "
        << 100 * fo.ci_level << "% parametric-bootstrap percentiles.</p>\n";
    }
    if (!s_->warnings.empty()) {
      f << "<ul class=\"w\">";
      for (const std::string& w : s_->warnings)
        f << "<li>" << Html(w) << "</li>";
      f << "</ul>\n";
    }
    for (size_t gi = 0; gi < s_->fits.size(); ++gi) {
      const GroupFit& g = s_->fits[gi];
      f << "<h2>Observer " << Html(g.data.observer);
      for (size_t i = 0; i < g.data.condition.size(); ++i) {
        f << ", " << Html(s_->input.condition_columns[i]) << " "
          << Html(g.data.condition[i]);
      }
      f << "</h2>\n";
      if (gi < group_stems.size()) {
        for (const std::string& st : group_stems[gi]) {
          f << "<p><img src=\"" << Html(st) << ".png\" alt=\"" << Html(st)
            << "\"></p>\n";
        }
      }
      f << "<table><tr><th>model</th><th>θ (deg)</th><th>threshold</th>"
           "<th>slope</th><th>β</th><th>guess</th><th>lapse</th><th>n</th>"
           "<th>deviance</th><th>warnings</th></tr>\n";
      for (const ModelFit& m : g.fit.models) {
        if (!m.fitted) continue;
        for (const CurveFit& c : m.curves) {
          f << "<tr><td>" << ThetaModelName(m.model) << "</td><td>"
            << Short(c.theta_deg, "%g") << "</td><td>" << Est(c.threshold)
            << "</td><td>" << Est(c.slope) << "</td><td>" << Est(c.beta)
            << "</td><td>" << Est(c.guess) << "</td><td>" << Est(c.lapse)
            << "</td><td>" << c.n_trials << "</td><td>" << Short(c.deviance)
            << "</td><td class=\"w\">" << Html(Join(c.warnings, "; "))
            << "</td></tr>\n";
        }
      }
      f << "</table>\n<table><tr><th>model</th><th>free parameters</th>"
           "<th>log-likelihood</th><th>deviance (df)</th><th>p χ²</th>"
           "<th>p Monte-Carlo</th><th>AIC</th><th>κ</th><th>k</th>"
           "<th>notes</th></tr>\n";
      for (const ModelFit& m : g.fit.models) {
        f << "<tr><td>" << ThetaModelName(m.model) << "</td>";
        if (m.fitted) {
          f << "<td>" << m.num_free_parameters << "</td><td>"
            << Short(m.loglik, "%.6g") << "</td><td>" << Short(m.deviance)
            << " (" << m.deviance_df << ")</td><td>" << Short(m.deviance_p_chi2)
            << "</td><td>" << Short(m.deviance_p_mc) << "</td><td>"
            << Short(m.aic, "%.6g") << "</td><td>" << Est(m.kappa)
            << "</td><td>" << Est(m.k) << "</td>";
        } else {
          f << "<td colspan=\"8\">not fitted</td>";
        }
        f << "<td class=\"w\">" << Html(Join(m.warnings, "; "))
          << "</td></tr>\n";
      }
      f << "</table>\n";
      if (!g.fit.comparisons.empty()) {
        f << "<table><tr><th>reduced</th><th>full</th><th>LR χ²</th>"
             "<th>df</th><th>p</th></tr>\n";
        for (const ModelComparison& c : g.fit.comparisons) {
          f << "<tr><td>" << ThetaModelName(c.reduced) << "</td><td>"
            << ThetaModelName(c.full) << "</td><td>" << Short(c.statistic)
            << "</td><td>" << c.df << "</td><td>" << Short(c.p_value)
            << "</td></tr>\n";
        }
        f << "</table>\n";
      }
    }
    if (!s_->group.empty()) {
      f << "<h2>Across observers</h2>\n<table><tr><th>model</th>"
           "<th>condition</th><th>θ (deg)</th><th>quantity</th><th>observers"
           "</th><th>mean</th><th>SD</th><th>SEM</th></tr>\n";
      for (const GroupStatistic& g : s_->group) {
        f << "<tr><td>" << ThetaModelName(g.model) << "</td><td>"
          << Html(Join(g.condition, ", ")) << "</td><td>"
          << Short(g.theta_deg, "%g") << "</td><td>" << g.quantity
          << "</td><td>" << g.n_observers << "</td><td>" << Short(g.mean)
          << "</td><td>" << Short(g.sd) << "</td><td>" << Short(g.sem)
          << "</td></tr>\n";
      }
      f << "</table>\n";
    }
    for (size_t i = 0; i < s_->scaling.size(); ++i) {
      const ScalingResult& r = s_->scaling[i];
      f << "<h2>Paired-comparison scaling: " << ScalingMethodName(r.method)
        << "</h2>\n";
      if (i < scale_stems.size() && !scale_stems[i].empty()) {
        f << "<p><img src=\"" << Html(scale_stems[i]) << ".png\" alt=\""
          << Html(scale_stems[i]) << "\"></p>\n";
      }
      f << "<table><tr><th>item</th><th>scale value</th><th>comparisons"
           "</th></tr>\n";
      for (const ScaleValue& v : r.items) {
        f << "<tr><td>" << Html(v.item) << "</td><td>" << Est(v.value)
          << "</td><td>" << v.comparisons << "</td></tr>\n";
      }
      f << "</table>\n<p>Deviance " << Short(r.deviance) << " on "
        << r.deviance_df << " df (p χ² " << Short(r.deviance_p_chi2)
        << ", Monte-Carlo " << Short(r.deviance_p_mc) << ").</p>\n";
      if (!r.warnings.empty()) {
        f << "<p class=\"w\">" << Html(Join(r.warnings, "; ")) << "</p>\n";
      }
    }
    f << internal::PopulationHtml(*s_);
    f << "<p>Numbers to full precision: fits.tsv, models.tsv, tests.tsv, "
         "group.tsv, scaling.tsv, fits.json.</p>\n</body></html>\n";
    return true;
  }

 private:
  const AnalysisOptions& o_;
  AnalysisSummary* s_;
};

}  // namespace

bool WriteAnalysisOutputs(const AnalysisOptions& options,
                          AnalysisSummary* summary, std::string* error) {
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec || !fs::is_directory(options.out_dir)) {
    *error = options.out_dir + ": cannot create the output folder";
    return false;
  }
  summary->files_written.clear();
  Writer w(options, summary);
  std::vector<std::vector<std::string>> group_stems;
  std::vector<std::string> scale_stems;
  if (summary->input.kind != InputKind::kPaired) {
    if (!w.FitsTsv(error) || !w.ModelsTsv(error) || !w.GroupTsv(error)) {
      return false;
    }
    if (!internal::WritePopulationTables(options, summary, error)) return false;
  } else if (!w.ScalingTsv(error)) {
    return false;
  }
  w.Plots(&group_stems, &scale_stems);
  internal::WritePopulationPlots(options, summary);
  return w.FitsJson(error) && w.ReportHtml(group_stems, scale_stems, error);
}

}  // namespace relief::analysis
