// The output files of `relief analyse` (docs/ANALYSIS.md): TSV tables,
// fits.json, plots and report.html. Every file is written whole under its
// final name or not at all (relief/base/file.h).
#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "internal/population_report.h"
#include "internal/replicates.h"
#include "relief/analysis/analyse.h"
#include "relief/analysis/plots.h"
#include "relief/base/file.h"
#include "relief/base/format.h"

namespace relief::analysis {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Num(double v) { return FormatNumber(v); }
std::string Num(const std::optional<double>& v) { return FormatNumber(v); }
std::string Short(const std::optional<double>& v, int digits = 4) {
  if (!v || !std::isfinite(*v)) return "n/a";
  return FormatSignificant(*v, digits);
}
json J(const std::optional<double>& v) {
  if (v && std::isfinite(*v)) return *v;
  return nullptr;
}
json J(double v) { return J(std::optional<double>(v)); }
json J(const Estimate& e) {
  json intervals = json::array();
  for (const Interval& i : e.intervals) {
    intervals.push_back(
        {{"kind", IntervalKindName(i.kind)}, {"lo", J(i.lo)}, {"hi", J(i.hi)}});
  }
  return json{{"value", J(e.value)},
              {"se", J(e.se)},
              {"lo", J(e.lo)},
              {"hi", J(e.hi)},
              {"interval", IntervalKindName(e.interval)},
              {"free", e.free},
              {"at_bound", e.at_bound},
              {"intervals", intervals}};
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

std::string Base64(const std::string& bytes) {
  std::string out(4 * ((bytes.size() + 2) / 3) + 1, '\0');
  const int n =
      EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()),
                      reinterpret_cast<const unsigned char*>(bytes.data()),
                      static_cast<int>(bytes.size()));
  out.resize(n > 0 ? n : 0);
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
  row->push_back(e.interval == IntervalKind::kNone
                     ? "n/a"
                     : std::string(IntervalKindName(e.interval)));
}

std::string Percent(double level) {
  return FormatSignificant(100.0 * level, 3) + " %";
}

// "[lo, hi]" with unbounded sides spelled out.
std::string IntervalText(const std::optional<double>& lo,
                         const std::optional<double>& hi) {
  return "[" + (lo ? Short(lo) : std::string("unbounded")) + ", " +
         (hi ? Short(hi) : std::string("unbounded")) + "]";
}

class Writer {
 public:
  Writer(const AnalysisOptions& o, AnalysisSummary* s) : o_(o), s_(s) {}

  Status Emit(const std::string& name, const std::string& content) {
    const fs::path p = fs::path(o_.out_dir) / name;
    RELIEF_RETURN_IF_ERROR(WriteFileAtomic(p.string(), content));
    s_->files_written.push_back(name);
    return Status::Ok();
  }

  std::vector<std::string> CriteriaNames() const {
    std::vector<std::string> out;
    for (double c : s_->fit_options.criteria) {
      out.push_back("threshold_" + FormatNumber(c));
    }
    return out;
  }

  std::string Estimator() const {
    return s_->fit_options.prior.enabled ? "map" : "ml";
  }

  Status FitsTsv() {
    std::ostringstream f;
    std::vector<std::string> head = {"observer", "model"};
    for (const std::string& c : s_->input.condition_columns) head.push_back(c);
    head.push_back("theta_deg");
    head.push_back("family");
    head.push_back("estimator");
    std::vector<std::string> est = {"threshold", "slope", "alpha",
                                    "beta",      "guess", "lapse",
                                    "rho",       "kappa", "k"};
    for (const std::string& c : CriteriaNames()) est.push_back(c);
    for (const std::string& e : est) {
      for (const char* suffix : {"", "_se", "_lo", "_hi", "_interval"}) {
        head.push_back(e + suffix);
      }
    }
    for (const char* c :
         {"loglik", "deviance", "n", "n_levels", "x_min", "x_max",
          "model_loglik", "model_deviance", "model_deviance_df",
          "deviance_p_chi2", "deviance_p_mc", "aic", "converged", "flags",
          "warnings"}) {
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
          row.push_back(Estimator());
          for (const Estimate* e :
               {&c.threshold, &c.slope, &c.alpha, &c.beta, &c.guess, &c.lapse,
                &c.rho, &m.kappa, &m.k}) {
            EstimateCells(&row, *e);
          }
          for (const auto& [crit, e] : c.thresholds_at) EstimateCells(&row, e);
          std::vector<std::string> flags = c.flags;
          for (const std::string& fl : m.flags) {
            if (std::find(flags.begin(), flags.end(), fl) == flags.end()) {
              flags.push_back(fl);
            }
          }
          std::vector<std::string> warnings = c.warnings;
          warnings.insert(warnings.end(), m.warnings.begin(), m.warnings.end());
          for (const std::string& v :
               {Num(c.loglik), Num(c.deviance), std::to_string(c.n_trials),
                std::to_string(c.n_levels), Num(c.x_min), Num(c.x_max),
                Num(m.loglik), Num(m.deviance), std::to_string(m.deviance_df),
                Num(m.deviance_p_chi2), Num(m.deviance_p_mc), Num(m.aic),
                std::string(m.converged ? "1" : "0"), Cell(Join(flags, ",")),
                Cell(Join(warnings, "; "))}) {
            row.push_back(v);
          }
          f << Join(row, "\t") << "\n";
        }
      }
    }
    return Emit("fits.tsv", f.str());
  }

  // Every interval of every reported number, one row each.
  Status IntervalsTsv() {
    std::ostringstream f;
    std::vector<std::string> head = {"observer"};
    for (const std::string& c : s_->input.condition_columns) head.push_back(c);
    for (const char* c : {"model", "theta_deg", "quantity", "value", "kind",
                          "level", "lo", "hi", "note"}) {
      head.push_back(c);
    }
    f << Join(head, "\t") << "\n";
    const std::string level = Num(s_->fit_options.ci_level);
    for (const GroupFit& g : s_->fits) {
      auto rows = [&](const ModelFit& m, const std::optional<double>& theta,
                      const std::string& q, const Estimate& e) {
        for (const Interval& i : e.intervals) {
          std::vector<std::string> row = {Cell(g.data.observer)};
          for (const std::string& v : g.data.condition) row.push_back(Cell(v));
          std::string note;
          if (!i.lo && !i.hi) {
            note = "unbounded";
          } else if (!i.hi) {
            note = "lower bound only";
          } else if (!i.lo) {
            note = "upper bound only";
          }
          if (!i.method.empty()) {
            note += (note.empty() ? "" : "; ") + i.method;
          }
          if (i.kind == e.interval) {
            note += note.empty() ? "reported" : "; reported";
          }
          for (const std::string& v :
               {std::string(ThetaModelName(m.model)), Num(theta), q,
                Num(e.value), std::string(IntervalKindName(i.kind)), level,
                Num(i.lo), Num(i.hi), Cell(note)}) {
            row.push_back(v);
          }
          f << Join(row, "\t") << "\n";
        }
      };
      for (const ModelFit& m : g.fit.models) {
        if (!m.fitted) continue;
        for (const CurveFit& c : m.curves) {
          rows(m, c.theta_deg, "threshold", c.threshold);
          rows(m, c.theta_deg, "slope", c.slope);
          rows(m, c.theta_deg, "alpha", c.alpha);
          rows(m, c.theta_deg, "beta", c.beta);
          rows(m, c.theta_deg, "guess", c.guess);
          rows(m, c.theta_deg, "lapse", c.lapse);
          if (s_->fit_options.beta_binomial) {
            rows(m, c.theta_deg, "rho", c.rho);
          }
          for (const auto& [crit, e] : c.thresholds_at) {
            rows(m, c.theta_deg, "threshold_" + FormatNumber(crit), e);
          }
        }
        if (m.model == ThetaModel::kTanPower) {
          rows(m, std::nullopt, "kappa", m.kappa);
          rows(m, std::nullopt, "k", m.k);
        }
      }
    }
    return Emit("intervals.tsv", f.str());
  }

  Status ModelsTsv() {
    std::ostringstream f;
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
                          "kappa_interval",
                          "k",
                          "k_se",
                          "k_lo",
                          "k_hi",
                          "k_interval",
                          "bootstrap_ok",
                          "flags",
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
        row.push_back(m.fitted && m.converged ? "1" : "0");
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
        row.push_back(Cell(Join(m.flags, ",")));
        row.push_back(Cell(Join(m.warnings, "; ")));
        f << Join(row, "\t") << "\n";
      }
    }
    RELIEF_RETURN_IF_ERROR(Emit("models.tsv", f.str()));
    std::ostringstream t;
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
    return Emit("tests.tsv", t.str());
  }

  Status GroupTsv() {
    if (s_->group.empty()) return Status::Ok();
    std::ostringstream f;
    std::vector<std::string> head = {"model"};
    for (const std::string& c : s_->input.condition_columns) head.push_back(c);
    for (const char* c : {"theta_deg", "quantity", "n_observers", "n_excluded",
                          "n_outside_levels", "mean", "sd", "sem"}) {
      head.push_back(c);
    }
    f << Join(head, "\t") << "\n";
    for (const GroupStatistic& g : s_->group) {
      std::vector<std::string> row = {std::string(ThetaModelName(g.model))};
      for (const std::string& v : g.condition) row.push_back(Cell(v));
      row.push_back(Num(g.theta_deg));
      row.push_back(g.quantity);
      row.push_back(std::to_string(g.n_observers));
      row.push_back(std::to_string(g.n_excluded));
      row.push_back(std::to_string(g.n_outside_levels));
      row.push_back(Num(g.mean));
      row.push_back(Num(g.sd));
      row.push_back(Num(g.sem));
      f << Join(row, "\t") << "\n";
    }
    return Emit("group.tsv", f.str());
  }

  Status ScalingTsv() {
    if (s_->scaling.empty()) return Status::Ok();
    std::ostringstream f;
    f << "method\titem\tvalue\tse\tlo\thi\tinterval\tcomparisons\tloglik\t"
         "deviance\tdeviance_df\tdeviance_p_chi2\tdeviance_p_mc\tconverged\t"
         "warnings\n";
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
    return Emit("scaling.tsv", f.str());
  }

  json CurveJson(const CurveFit& c) const {
    json j = {{"theta_deg", J(c.theta_deg)}, {"threshold", J(c.threshold)},
              {"slope", J(c.slope)},         {"alpha", J(c.alpha)},
              {"beta", J(c.beta)},           {"guess", J(c.guess)},
              {"lapse", J(c.lapse)},         {"loglik", J(c.loglik)},
              {"deviance", J(c.deviance)},   {"n", c.n_trials},
              {"n_levels", c.n_levels},      {"x_min", J(c.x_min)},
              {"x_max", J(c.x_max)},         {"flags", c.flags},
              {"warnings", c.warnings}};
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

  // The methods in words, as computed.
  std::string IntervalsInWords() const {
    const PsychometricFitOptions& fo = s_->fit_options;
    std::string s = Percent(fo.ci_level) + " ";
    if (!fo.profile) {
      s += "Wald intervals (observed Fisher information) for every quantity";
    } else if (fo.prior.enabled) {
      s += "posterior intervals (equal-tailed, of the marginal posterior on a "
           "grid with the other parameters integrated by the Laplace "
           "approximation) for threshold, slope, kappa and k; Wald "
           "intervals (observed information of the log posterior) for the "
           "other parameters";
    } else {
      s += "profile-likelihood intervals for threshold, slope, kappa and k; "
           "Wald intervals (observed Fisher information) for the other "
           "parameters";
    }
    return s;
  }

  std::string BootstrapInWords() const {
    const PsychometricFitOptions& fo = s_->fit_options;
    if (fo.bootstrap == 0) return "no bootstrap was run";
    bool cancelled = false;
    int ok_min = fo.bootstrap;
    for (const GroupFit& g : s_->fits) {
      for (const ModelFit& m : g.fit.models) {
        cancelled = cancelled || m.bootstrap_cancelled;
        if (m.fitted) ok_min = std::min(ok_min, m.bootstrap_ok);
      }
    }
    if (cancelled || !s_->cancelled.empty()) {
      return "the bootstrap was cancelled: no bootstrap intervals";
    }
    return std::to_string(fo.bootstrap) + " " +
           std::string(BootstrapKindName(fo.bootstrap_kind)) +
           " bootstrap replicates (seed " + std::to_string(fo.seed) + ", " +
           std::to_string(ok_min) +
           " or more converged per model): percentile and BCa intervals (in "
           "intervals.tsv and fits.json; the tables below show them for "
           "threshold, slope, kappa and k)";
  }

  // fits.json's "input": the files read (with their SHA-256), the
  // observers and the columns.
  json InputJson() const {
    json files = json::array();
    for (size_t i = 0; i < s_->input.files.size(); ++i) {
      const auto& [path, kind] = s_->input.files[i];
      const std::string hash =
          i < s_->input_hashes.size() ? s_->input_hashes[i].second : "";
      files.push_back({{"path", path},
                       {"read_as", kind},
                       {"sha256", hash.empty() ? json(nullptr) : json(hash)}});
    }
    return {{"kind", InputKindName(s_->input.kind)},
            {"files", files},
            {"observers", s_->input.observers},
            {"condition_columns", s_->input.condition_columns},
            {"x_column", s_->input.kind == InputKind::kTrialLog
                             ? o_.input.x_column
                             : std::string("x")}};
  }

  // fits.json's "options": the fit options, with the estimator, standard
  // errors and intervals in words.
  json OptionsJson() const {
    const PsychometricFitOptions& fo = s_->fit_options;
    auto rate = [](const RateOption& r) {
      return r.free
                 ? json{{"free", true}, {"lower", r.lower}, {"upper", r.upper}}
                 : json{{"free", false}, {"value", r.value}};
    };
    json models = json::array();
    for (ThetaModel m : fo.models) models.push_back(ThetaModelName(m));
    return {
        {"family", FamilyName(fo.family)},
        {"guess", rate(fo.guess)},
        {"lapse", rate(fo.lapse)},
        {"overdispersion", fo.beta_binomial ? "beta-binomial" : "none"},
        {"models", models},
        {"estimator",
         fo.prior.enabled ? "maximum a posteriori" : "maximum likelihood"},
        {"prior", fo.prior.source},
        {"bootstrap", fo.bootstrap},
        {"bootstrap_kind", BootstrapKindName(fo.bootstrap_kind)},
        {"seed", fo.seed},
        {"ci_level", fo.ci_level},
        {"criteria", fo.criteria},
        {"standard_errors",
         std::string("observed Fisher information (numerical Hessian of the ") +
             (fo.prior.enabled ? "log posterior" : "log-likelihood") +
             " at the estimate), delta method for derived quantities; null "
             "where the information is near singular"},
        {"intervals", IntervalsInWords()},
        {"bootstrap_intervals", BootstrapInWords()}};
  }

  // One model of a group in fits.json: its fit statistics and curves (only
  // when it was fitted).
  json ModelJson(const ModelFit& m) const {
    json mj = {{"model", ThetaModelName(m.model)},
               {"fitted", m.fitted},
               {"converged", m.fitted && m.converged},
               {"flags", m.flags},
               {"prior", m.prior},
               {"warnings", m.warnings}};
    if (!m.fitted) return mj;
    mj["loglik"] = J(m.loglik);
    mj["deviance"] = J(m.deviance);
    mj["deviance_df"] = m.deviance_df;
    mj["deviance_p_chi2"] = J(m.deviance_p_chi2);
    mj["deviance_p_mc"] = J(m.deviance_p_mc);
    mj["aic"] = J(m.aic);
    mj["ml_loglik"] = J(m.ml_loglik);
    mj["n_free_parameters"] = m.num_free_parameters;
    mj["n_observations"] = m.num_observations;
    mj["bootstrap_ok"] = m.bootstrap_ok;
    mj["bootstrap_cancelled"] = m.bootstrap_cancelled;
    if (m.model == ThetaModel::kTanPower) {
      mj["kappa"] = J(m.kappa);
      mj["k"] = J(m.k);
    }
    json cs = json::array();
    for (const CurveFit& c : m.curves) cs.push_back(CurveJson(c));
    mj["curves"] = cs;
    return mj;
  }

  // One group (observer and condition) in fits.json's "fits": its models
  // and the likelihood-ratio tests between them.
  json GroupFitJson(const GroupFit& g) const {
    json cond = json::object();
    for (size_t i = 0; i < g.data.condition.size(); ++i) {
      cond[s_->input.condition_columns[i]] = g.data.condition[i];
    }
    json ms = json::array();
    for (const ModelFit& m : g.fit.models) ms.push_back(ModelJson(m));
    json tests = json::array();
    for (const ModelComparison& c : g.fit.comparisons) {
      tests.push_back({{"reduced", ThetaModelName(c.reduced)},
                       {"full", ThetaModelName(c.full)},
                       {"lr_statistic", J(c.statistic)},
                       {"df", c.df},
                       {"p_value", J(c.p_value)}});
    }
    return {{"observer", g.data.observer},
            {"condition", cond},
            {"models", ms},
            {"tests", tests},
            {"warnings", g.fit.warnings}};
  }

  // fits.json's "group": the statistics across observers.
  json GroupStatisticsJson() const {
    json group = json::array();
    for (const GroupStatistic& g : s_->group) {
      group.push_back({{"model", ThetaModelName(g.model)},
                       {"condition", g.condition},
                       {"theta_deg", J(g.theta_deg)},
                       {"quantity", g.quantity},
                       {"n_observers", g.n_observers},
                       {"n_excluded", g.n_excluded},
                       {"n_outside_levels", g.n_outside_levels},
                       {"mean", J(g.mean)},
                       {"sd", J(g.sd)},
                       {"sem", J(g.sem)}});
    }
    return group;
  }

  // fits.json's "scaling": one entry per paired-comparison scaling method.
  json ScalingJson() const {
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
    return scaling;
  }

  Status FitsJson() {
    json root;
    root["provenance"] = {{"software", o_.provenance.software},
                          {"command_line", o_.provenance.command_line},
                          {"started", o_.provenance.started}};
    root["input"] = InputJson();
    root["options"] = OptionsJson();
    json fits = json::array();
    for (const GroupFit& g : s_->fits) fits.push_back(GroupFitJson(g));
    root["fits"] = fits;
    root["group"] = GroupStatisticsJson();
    root["scaling"] = ScalingJson();
    root["cancelled"] =
        s_->cancelled.empty() ? json(nullptr) : json(s_->cancelled);
    if (!s_->population.empty()) {
      root["population"] = internal::PopulationJson(*s_);
    }
    root["warnings"] = s_->warnings;
    return Emit("fits.json", root.dump(2) + "\n");
  }

  std::string XLabel() const {
    if (s_->input.kind != InputKind::kTrialLog) return "x";
    if (o_.input.x_column == "s") return "s (2.5D magnitude)";
    return o_.input.x_column;
  }

  std::string BandNote(const ModelFit& m) const {
    const PsychometricFitOptions& fo = s_->fit_options;
    IntervalKind band = IntervalKind::kNone;
    for (const CurveFit& c : m.curves) {
      if (c.band != IntervalKind::kNone) band = c.band;
    }
    std::string what;
    if (band == IntervalKind::kPercentile) {
      what = Percent(fo.ci_level) + " pointwise bootstrap band (" +
             std::to_string(m.bootstrap_ok) + " replicates)";
    } else if (band == IntervalKind::kWald) {
      what =
          Percent(fo.ci_level) + " pointwise Wald band (observed information)";
    } else {
      what = "no band (information near singular)";
    }
    return std::string(ThetaModelName(m.model)) + " model, " +
           std::string(FamilyName(fo.family)) + "; " + what +
           "; dot area ~ trials";
  }

  // The model a group's curve plot shows: the independent model, else the
  // first fitted one; null when no model was fitted.
  static const ModelFit* ShownModel(const GroupFit& g) {
    const ModelFit* shown = g.fit.Find(ThetaModel::kIndependent);
    if (!shown || !shown->fitted) {
      for (const ModelFit& m : g.fit.models) {
        if (m.fitted) {
          shown = &m;
          break;
        }
      }
    }
    if (!shown || !shown->fitted) return nullptr;
    return shown;
  }

  // The title of a group's plots: its observer and condition.
  std::string GroupTitle(const GroupFit& g) const {
    std::string title = "observer " + g.data.observer;
    for (size_t i = 0; i < g.data.condition.size(); ++i) {
      title +=
          ", " + s_->input.condition_columns[i] + " " + g.data.condition[i];
    }
    return title;
  }

  // One angle of a curve plot: the observed proportions and the fitted
  // curve with its band.
  static CurveSeries CurveSeriesFor(const GroupFit& g, const CurveFit& c) {
    CurveSeries s;
    s.label = c.theta_deg ? "θ = " + Short(c.theta_deg, 6) + "°"
                          : std::string("all trials");
    for (const CurveData& d : g.data.curves) {
      if (d.theta_deg != c.theta_deg) continue;
      for (const BinomialPoint& p : d.points) {
        if (p.n == 0) continue;
        s.x.push_back(p.x);
        s.proportion.push_back(static_cast<double>(p.k) / p.n);
        s.n.push_back(static_cast<int>(std::min<int64_t>(p.n, 1 << 30)));
      }
    }
    s.fit_x = c.band_x;
    s.fit_y = c.band_psi;
    s.band_lo = c.band_lo;
    s.band_hi = c.band_hi;
    return s;
  }

  // The psychometric curves of one group under the model `shown`.
  CurvePlot GroupCurvePlot(const GroupFit& g, const ModelFit& shown,
                           const std::string& title) const {
    // A curve plot stays readable up to a dozen angles.
    constexpr size_t kMaxCurvesPlotted = 12;
    CurvePlot cp;
    cp.title = title;
    cp.x_label = XLabel();
    cp.note = BandNote(shown);
    if (shown.curves.size() > kMaxCurvesPlotted) {
      cp.note += "; the first " + std::to_string(kMaxCurvesPlotted) + " of " +
                 std::to_string(shown.curves.size()) + " angles";
    }
    for (const CurveFit& c : shown.curves) {
      if (cp.series.size() >= kMaxCurvesPlotted) break;
      cp.series.push_back(CurveSeriesFor(g, c));
    }
    return cp;
  }

  // The words for the threshold bars of a threshold plot.
  static const char* BarIntervalName(IntervalKind kind) {
    return kind == IntervalKind::kProfile      ? "profile-likelihood"
           : kind == IntervalKind::kPosterior  ? "posterior"
           : kind == IntervalKind::kWald       ? "Wald"
           : kind == IntervalKind::kPercentile ? "bootstrap percentile"
                                               : "no";
  }

  // The fitted tan-power threshold across the plotted angles (5 degrees
  // beyond them, within [2, 88]) on a threshold plot.
  static void AddTanPowerCurve(const ModelFit& tan, ThresholdPlot* tp) {
    double lo = 90, hi = 0;
    for (double t : tp->theta_deg) {
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
    lo = std::max(lo - 5, 2.0);
    hi = std::min(hi + 5, 88.0);
    for (int i = 0; i <= 100; ++i) {
      const double th = lo + (hi - lo) * i / 100;
      tp->fit_theta_deg.push_back(th);
      tp->fit_threshold.push_back(
          TanPowerThreshold(*tan.kappa.value, *tan.k.value, th));
    }
    tp->fit_label = "tan-power: κ = " + Short(tan.kappa.value) +
                    ", k = " + Short(tan.k.value, 3);
  }

  // Threshold against angle under the independent model `ind`, with the
  // tan-power curve when that model was fitted.
  ThresholdPlot GroupThresholdPlot(const GroupFit& g, const ModelFit& ind,
                                   const std::string& title) const {
    ThresholdPlot tp;
    tp.title = title;
    tp.y_label = "threshold " + XLabel() + " (F = 0.5)";
    IntervalKind kind = IntervalKind::kNone;
    for (const CurveFit& c : ind.curves) {
      if (!c.theta_deg || !c.threshold.value) continue;
      tp.theta_deg.push_back(*c.theta_deg);
      tp.threshold.push_back(*c.threshold.value);
      tp.lo.push_back(c.threshold.lo);
      tp.hi.push_back(c.threshold.hi);
      if (c.threshold.interval != IntervalKind::kNone) {
        kind = c.threshold.interval;
      }
    }
    tp.note = "bars: " + Percent(s_->fit_options.ci_level) + " " +
              BarIntervalName(kind) +
              " intervals; a bar cut at the frame runs beyond it";
    const ModelFit* tan = g.fit.Find(ThetaModel::kTanPower);
    if (tan && tan->fitted && tan->kappa.value && tan->k.value) {
      AddTanPowerCurve(*tan, &tp);
    }
    return tp;
  }

  // Plots of one group; their stems (without extension).
  std::vector<std::string> GroupPlots(const GroupFit& g, std::string* error) {
    std::vector<std::string> stems;
    const ModelFit* shown = ShownModel(g);
    if (!shown) return stems;
    const std::string title = GroupTitle(g);
    const std::string stem = "curves_" + Tag(g);
    if (!WriteCurvePlot(GroupCurvePlot(g, *shown, title),
                        (fs::path(o_.out_dir) / stem).string(), error)) {
      return {};
    }
    stems.push_back(stem);
    const ModelFit* ind = g.fit.Find(ThetaModel::kIndependent);
    if (s_->input.has_theta && ind && ind->fitted && ind->curves.size() >= 2) {
      const std::string tstem = "thresholds_" + Tag(g);
      if (!WriteThresholdPlot(GroupThresholdPlot(g, *ind, title),
                              (fs::path(o_.out_dir) / tstem).string(), error)) {
        return stems;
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

  void Plots(std::vector<std::vector<std::string>>* group_stems,
             std::vector<std::string>* scale_stems) {
    if (!o_.plots) return;
    if (!PlottingAvailable()) {
      s_->warnings.push_back(
          "plots skipped: PLplot's pngcairo and svg devices are missing");
      return;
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
  }

  // The value, its SE and its reported interval, named.
  static std::string Est(const Estimate& e) {
    if (!e.value) return "n/a";
    std::string s = Short(e.value);
    if (e.se) s += " ± " + Short(e.se, 2);
    if (e.interval != IntervalKind::kNone) {
      s += " " + IntervalText(e.lo, e.hi) + "<sub>" +
           std::string(IntervalKindName(e.interval)) + "</sub>";
    }
    if (!e.free && !e.at_bound && !e.se && e.intervals.empty()) {
      s += " <sub>fixed</sub>";
    }
    if (e.at_bound) s += " <sub>at bound</sub>";
    return s;
  }

  // An <img> with the PNG embedded, so that the report stands alone.
  std::string Image(const std::string& stem) const {
    const Result<std::string> png = ReadFile(
        (fs::path(o_.out_dir) / (stem + ".png")).string(), int64_t{64} << 20);
    if (!png.ok()) return "";
    return "<p><img src=\"data:image/png;base64," + Base64(*png) + "\" alt=\"" +
           Html(stem) + "\"><br><span class=\"f\">" + Link(stem + ".svg") +
           " (vector)</span></p>\n";
  }

  // A link to an output file when it exists, its name otherwise.
  std::string Link(const std::string& name) const {
    if (fs::exists(fs::path(o_.out_dir) / name)) {
      return "<a href=\"" + Html(name) + "\">" + Html(name) + "</a>";
    }
    return Html(name);
  }

  Status ReportHtml(const std::vector<std::vector<std::string>>& group_stems,
                    const std::vector<std::string>& scale_stems) {
    std::ostringstream f;
    f << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>relief "
         "analyse</title>\n<style>body{font-family:sans-serif;max-width:"
         "1150px;margin:auto;padding:0 1em}table{border-collapse:collapse;"
         "font-size:88%;margin:0.6em 0}td,th{border:1px solid #bbb;padding:"
         "2px 6px;text-align:right;vertical-align:top}th{background:#eee}"
         "td.l,th.l{text-align:left}img{max-width:100%}.w{color:#a40}"
         ".f{font-size:85%;color:#555}sub{color:#555}</style>"
         "</head><body>\n<h1>relief analyse</h1>\n";
    if (!s_->cancelled.empty()) {
      f << "<p class=\"w\"><b>" << Html(s_->cancelled) << ".</b></p>\n";
    }
    HtmlProvenance(f);
    if (s_->input.kind != InputKind::kPaired) HtmlMethods(f);
    if (!s_->warnings.empty()) {
      f << "<ul class=\"w\">";
      for (const std::string& w : s_->warnings) {
        f << "<li>" << Html(w) << "</li>";
      }
      f << "</ul>\n";
    }
    for (size_t gi = 0; gi < s_->fits.size(); ++gi) {
      HtmlObserver(f, s_->fits[gi],
                   gi < group_stems.size() ? &group_stems[gi] : nullptr);
    }
    HtmlGroupStatistics(f);
    HtmlScaling(f, scale_stems);
    f << internal::PopulationHtml(*s_);
    HtmlFiles(f);
    return Emit("report.html", f.str());
  }

  // The software, command, date and input files of the run.
  void HtmlProvenance(std::ostringstream& f) const {
    f << "<h2>Provenance</h2>\n<table><tr><th class=\"l\">software</th><td "
         "class=\"l\">"
      << Html(o_.provenance.software.empty() ? "relief"
                                             : o_.provenance.software)
      << "</td></tr><tr><th class=\"l\">command</th><td class=\"l\"><code>"
      << Html(o_.provenance.command_line.empty() ? "(library call)"
                                                 : o_.provenance.command_line)
      << "</code></td></tr><tr><th class=\"l\">date</th><td class=\"l\">"
      << Html(o_.provenance.started) << "</td></tr></table>\n";
    f << "<table><tr><th class=\"l\">input file</th><th class=\"l\">read as"
         "</th><th class=\"l\">SHA-256</th></tr>\n";
    for (size_t i = 0; i < s_->input.files.size(); ++i) {
      const auto& [path, kind] = s_->input.files[i];
      const std::string hash =
          i < s_->input_hashes.size() ? s_->input_hashes[i].second : "";
      f << "<tr><td class=\"l\">" << Html(path) << "</td><td class=\"l\">"
        << Html(kind) << "</td><td class=\"l\"><code>"
        << Html(hash.empty() ? "n/a" : hash) << "</code></td></tr>\n";
    }
    f << "</table>\n<p>Input kind <b>" << InputKindName(s_->input.kind)
      << "</b> ("
      << (o_.input.kind == InputKind::kAuto ? "detected from the headers"
                                            : "forced by --input-kind")
      << ").</p>\n";
  }

  // The methods, as computed: family, rates, estimator, intervals,
  // bootstrap and the priors used.
  void HtmlMethods(std::ostringstream& f) const {
    const PsychometricFitOptions& fo = s_->fit_options;
    auto rate = [](const RateOption& r) {
      return r.free ? "free in [" + FormatSignificant(r.lower, 4) + ", " +
                          FormatSignificant(r.upper, 4) + "]"
                    : "fixed at " + FormatSignificant(r.value, 4);
    };
    f << "<h2>Methods</h2>\n<p>Family <b>" << FamilyName(fo.family)
      << "</b>; guess rate " << rate(fo.guess) << "; lapse rate "
      << rate(fo.lapse) << "; overdispersion "
      << (fo.beta_binomial ? "beta-binomial" : "none (binomial)")
      << ". Estimates: <b>"
      << (fo.prior.enabled ? "maximum a posteriori" : "maximum likelihood")
      << "</b>"
      << (fo.prior.enabled ? " (prior: " + Html(fo.prior.source) + ")" : "")
      << ", from several starting points (a grid over threshold, spread and "
         "free rates, and the optimum of the nested model); convergence as "
         "Ceres reports it, checked by the gradient and Hessian at the "
         "end. Standard errors (±) from the observed Fisher information "
         "(the negative Hessian of the "
      << (fo.prior.enabled ? "log posterior" : "log-likelihood")
      << "); none where it is near singular. Intervals: "
      << Html(IntervalsInWords()) << ". Bootstrap: " << Html(BootstrapInWords())
      << ".</p>\n";
    std::vector<std::string> prior_lines;
    for (const GroupFit& g : s_->fits) {
      for (const ModelFit& m : g.fit.models) {
        for (const std::string& p : m.prior) {
          if (prior_lines.size() < 12 &&
              std::find(prior_lines.begin(), prior_lines.end(), p) ==
                  prior_lines.end()) {
            prior_lines.push_back(p);
          }
        }
      }
    }
    if (!prior_lines.empty()) {
      f << "<p>Prior (per curve, from its tested levels):</p><ul>";
      for (const std::string& p : prior_lines) {
        f << "<li>" << Html(p) << "</li>";
      }
      f << "</ul>\n";
    }
  }

  // One observer (and condition): plots, the curves of every model, the
  // models' fit statistics, their comparisons, the bootstrap.
  void HtmlObserver(std::ostringstream& f, const GroupFit& g,
                    const std::vector<std::string>* stems) const {
    const PsychometricFitOptions& fo = s_->fit_options;
    f << "<h2>Observer " << Html(g.data.observer);
    for (size_t i = 0; i < g.data.condition.size(); ++i) {
      f << ", " << Html(s_->input.condition_columns[i]) << " "
        << Html(g.data.condition[i]);
    }
    f << "</h2>\n";
    if (stems != nullptr) {
      for (const std::string& st : *stems) f << Image(st);
    }
    f << "<table><tr><th>model</th><th>θ (deg)</th><th>threshold</th>"
         "<th>slope</th><th>β</th><th>guess</th><th>lapse</th><th>n</th>"
         "<th>deviance</th><th class=\"l\">warnings</th></tr>\n";
    for (const ModelFit& m : g.fit.models) {
      if (!m.fitted) continue;
      for (const CurveFit& c : m.curves) {
        f << "<tr><td>" << ThetaModelName(m.model) << "</td><td>"
          << Short(c.theta_deg, 6) << "</td><td>" << Est(c.threshold)
          << "</td><td>" << Est(c.slope) << "</td><td>" << Est(c.beta)
          << "</td><td>" << Est(c.guess) << "</td><td>" << Est(c.lapse)
          << "</td><td>" << c.n_trials << "</td><td>" << Short(c.deviance)
          << "</td><td class=\"l w\">" << Html(Join(c.warnings, "; "))
          << "</td></tr>\n";
      }
    }
    f << "</table>\n<table><tr><th>model</th><th>free parameters</th>"
         "<th>log-likelihood"
      << (fo.prior.enabled ? " at the MAP (maximum)" : "")
      << "</th><th>deviance (df)</th><th>p χ²</th>"
         "<th>p Monte-Carlo</th><th>AIC</th><th>κ</th><th>k</th>"
         "<th class=\"l\">notes</th></tr>\n";
    for (const ModelFit& m : g.fit.models) {
      f << "<tr><td>" << ThetaModelName(m.model) << "</td>";
      if (m.fitted) {
        f << "<td>" << m.num_free_parameters << "</td><td>"
          << Short(m.loglik, 6)
          << (fo.prior.enabled ? " (" + Short(m.ml_loglik, 6) + ")" : "")
          << "</td><td>" << Short(m.deviance) << " (" << m.deviance_df
          << ")</td><td>" << Short(m.deviance_p_chi2) << "</td><td>"
          << Short(m.deviance_p_mc) << "</td><td>" << Short(m.aic, 6)
          << "</td><td>" << Est(m.kappa) << "</td><td>" << Est(m.k) << "</td>";
      } else {
        f << "<td colspan=\"8\">not fitted</td>";
      }
      std::vector<std::string> notes = m.warnings;
      if (m.fitted && !m.converged)
        notes.insert(notes.begin(), "NOT CONVERGED");
      f << "<td class=\"l w\">" << Html(Join(notes, "; ")) << "</td></tr>\n";
    }
    f << "</table>\n";
    if (!g.fit.comparisons.empty()) {
      if (fo.prior.enabled) {
        f << "<p>AIC and the likelihood-ratio tests compare the models' "
             "maximum-likelihood fits.</p>\n";
      }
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
    BootstrapTable(f, g);
  }

  // The statistics across observers.
  void HtmlGroupStatistics(std::ostringstream& f) const {
    if (!s_->group.empty()) {
      f << "<h2>Across observers</h2>\n<p>Mean and between-observer SD of "
           "the estimates that were free, away from their bounds and from "
           "converged fits; the others are counted as left out.</p>\n"
           "<table><tr><th>model</th><th>condition</th><th>θ (deg)</th>"
           "<th>quantity</th><th>observers</th><th>left out</th><th>outside "
           "levels</th><th>mean</th><th>SD</th><th>SEM</th></tr>\n";
      for (const GroupStatistic& g : s_->group) {
        f << "<tr><td>" << ThetaModelName(g.model) << "</td><td>"
          << Html(Join(g.condition, ", ")) << "</td><td>"
          << Short(g.theta_deg, 6) << "</td><td>" << g.quantity << "</td><td>"
          << g.n_observers << "</td><td>" << g.n_excluded << "</td><td>"
          << g.n_outside_levels << "</td><td>" << Short(g.mean) << "</td><td>"
          << Short(g.sd) << "</td><td>" << Short(g.sem) << "</td></tr>\n";
      }
      f << "</table>\n";
    }
  }

  // The paired-comparison scales.
  void HtmlScaling(std::ostringstream& f,
                   const std::vector<std::string>& scale_stems) const {
    for (size_t i = 0; i < s_->scaling.size(); ++i) {
      const ScalingResult& r = s_->scaling[i];
      f << "<h2>Paired-comparison scaling: " << ScalingMethodName(r.method)
        << "</h2>\n";
      if (i < scale_stems.size() && !scale_stems[i].empty()) {
        f << Image(scale_stems[i]);
      }
      f << "<p>Standard errors (±) from the observed Fisher information; "
        << (r.bootstrap_ok > 0
                ? std::to_string(r.bootstrap_ok) +
                      " parametric bootstrap replicates give the percentile "
                      "intervals"
                : std::string("no bootstrap was run"))
        << ".</p>\n<table><tr><th>item</th><th>scale value</th><th>"
           "comparisons</th></tr>\n";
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
  }

  // Links to the other files of this run; the report itself comes last.
  void HtmlFiles(std::ostringstream& f) const {
    f << "<h2>Files</h2>\n<p>Numbers to full precision:";
    bool first = true;
    for (const std::string& name : s_->files_written) {
      if (name.size() > 4 &&
          (name.ends_with(".png") || name.ends_with(".svg"))) {
        continue;
      }
      f << (first ? " " : ", ") << Link(name);
      first = false;
    }
    f << ". Plots (PNG embedded above, SVG with text):";
    first = true;
    for (const std::string& name : s_->files_written) {
      if (!name.ends_with(".svg")) continue;
      f << (first ? " " : ", ") << Link(name);
      first = false;
    }
    if (first) f << " none";
    f << ".</p>\n</body></html>\n";
  }

  // Bootstrap intervals of threshold, slope, kappa and k, when run.
  void BootstrapTable(std::ostringstream& f, const GroupFit& g) const {
    bool any = false;
    for (const ModelFit& m : g.fit.models) any = any || m.bootstrap_ok > 0;
    if (!any) return;
    const PsychometricFitOptions& fo = s_->fit_options;
    f << "<p>" << Percent(fo.ci_level) << " "
      << BootstrapKindName(fo.bootstrap_kind)
      << " bootstrap intervals:</p>\n<table><tr><th>model</th><th>θ (deg)"
         "</th><th>quantity</th><th>estimate</th><th>percentile</th><th>BCa"
         "</th></tr>\n";
    auto row = [&](const ModelFit& m, const std::optional<double>& theta,
                   const char* q, const Estimate& e) {
      const Interval* pc = e.Find(IntervalKind::kPercentile);
      const Interval* bca = e.Find(IntervalKind::kBca);
      if (!pc && !bca) return;
      f << "<tr><td>" << ThetaModelName(m.model) << "</td><td>"
        << Short(theta, 6) << "</td><td>" << q << "</td><td>" << Short(e.value)
        << "</td><td>" << (pc ? IntervalText(pc->lo, pc->hi) : "n/a")
        << "</td><td>" << (bca ? IntervalText(bca->lo, bca->hi) : "undefined")
        << "</td></tr>\n";
    };
    for (const ModelFit& m : g.fit.models) {
      if (!m.fitted || m.bootstrap_ok == 0) continue;
      for (const CurveFit& c : m.curves) {
        row(m, c.theta_deg, "threshold", c.threshold);
        row(m, c.theta_deg, "slope", c.slope);
      }
      if (m.model == ThetaModel::kTanPower) {
        row(m, std::nullopt, "κ", m.kappa);
        row(m, std::nullopt, "k", m.k);
      }
    }
    f << "</table>\n";
  }

 private:
  const AnalysisOptions& o_;
  AnalysisSummary* s_;
};

}  // namespace

Status WriteAnalysisOutputs(const AnalysisOptions& options,
                            AnalysisSummary* summary) {
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec || !fs::is_directory(options.out_dir)) {
    return Status::IoError(options.out_dir +
                           ": cannot create the output folder");
  }
  summary->files_written.clear();
  Writer w(options, summary);
  std::vector<std::vector<std::string>> group_stems;
  std::vector<std::string> scale_stems;
  if (summary->input.kind != InputKind::kPaired) {
    RELIEF_RETURN_IF_ERROR(w.FitsTsv());
    RELIEF_RETURN_IF_ERROR(w.IntervalsTsv());
    RELIEF_RETURN_IF_ERROR(w.ModelsTsv());
    RELIEF_RETURN_IF_ERROR(w.GroupTsv());
    std::string error;
    if (!internal::WritePopulationTables(options, summary, &error)) {
      return Status::IoError(error);
    }
  } else {
    RELIEF_RETURN_IF_ERROR(w.ScalingTsv());
  }
  w.Plots(&group_stems, &scale_stems);
  internal::WritePopulationPlots(options, summary);
  RELIEF_RETURN_IF_ERROR(w.FitsJson());
  return w.ReportHtml(group_stems, scale_stems);
}

}  // namespace relief::analysis
