#include "relief/analysis/analyse.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "internal/population_report.h"

namespace relief::analysis {
namespace {

void AddStatistic(std::vector<GroupStatistic>* out, GroupStatistic s,
                  const std::vector<double>& values) {
  s.n_observers = static_cast<int>(values.size());
  if (values.empty()) return;
  double mean = 0;
  for (double v : values) mean += v;
  mean /= values.size();
  s.mean = mean;
  if (values.size() >= 2) {
    double ss = 0;
    for (double v : values) ss += (v - mean) * (v - mean);
    s.sd = std::sqrt(ss / (values.size() - 1));
    s.sem = *s.sd / std::sqrt(static_cast<double>(values.size()));
  }
  out->push_back(std::move(s));
}

// Means and between-observer spreads per condition, model and angle.
std::vector<GroupStatistic> Summarise(const std::vector<GroupFit>& fits) {
  std::vector<GroupStatistic> out;
  std::map<std::vector<std::string>, std::vector<const GroupFit*>> by_cond;
  std::vector<std::vector<std::string>> order;
  for (const GroupFit& g : fits) {
    if (!by_cond.count(g.data.condition)) order.push_back(g.data.condition);
    by_cond[g.data.condition].push_back(&g);
  }
  for (const auto& cond : order) {
    const auto& members = by_cond[cond];
    if (members.size() < 2) continue;
    for (const ModelFit& proto : members.front()->fit.models) {
      const ThetaModel model = proto.model;
      // Angles seen under this model.
      std::vector<std::optional<double>> thetas;
      for (const GroupFit* g : members) {
        const ModelFit* m = g->fit.Find(model);
        if (!m) continue;
        for (const CurveFit& c : m->curves) {
          bool seen = false;
          for (const auto& t : thetas) seen = seen || t == c.theta_deg;
          if (!seen) thetas.push_back(c.theta_deg);
        }
      }
      const char* names[] = {"threshold", "slope", "beta", "lapse"};
      for (const auto& theta : thetas) {
        for (const char* q : names) {
          std::vector<double> values;
          for (const GroupFit* g : members) {
            const ModelFit* m = g->fit.Find(model);
            if (!m) continue;
            for (const CurveFit& c : m->curves) {
              if (c.theta_deg != theta) continue;
              const Estimate& e = std::string(q) == "threshold" ? c.threshold
                                  : std::string(q) == "slope"   ? c.slope
                                  : std::string(q) == "beta"    ? c.beta
                                                                : c.lapse;
              if (e.value) values.push_back(*e.value);
            }
          }
          GroupStatistic s;
          s.model = model;
          s.condition = cond;
          s.theta_deg = theta;
          s.quantity = q;
          AddStatistic(&out, s, values);
        }
      }
      if (model == ThetaModel::kTanPower) {
        for (const char* q : {"kappa", "k"}) {
          std::vector<double> values;
          for (const GroupFit* g : members) {
            const ModelFit* m = g->fit.Find(model);
            if (!m || !m->fitted) continue;
            const Estimate& e = std::string(q) == "k" ? m->k : m->kappa;
            if (e.value) values.push_back(*e.value);
          }
          GroupStatistic s;
          s.model = model;
          s.condition = cond;
          s.quantity = q;
          AddStatistic(&out, s, values);
        }
      }
    }
  }
  return out;
}

}  // namespace

bool AnalysisOptions::IsValid(std::string* why) const {
  if (inputs.empty()) {
    if (why) *why = "no input files";
    return false;
  }
  if (out_dir.empty()) {
    if (why) *why = "no output folder (--out)";
    return false;
  }
  if (!input.IsValid(why)) return false;
  PsychometricFitOptions f = fit;
  if (guess) f.guess = *guess;
  if (lapse) f.lapse = *lapse;
  if (!f.IsValid(why)) return false;
  if (scaling.empty()) {
    if (why) *why = "no scaling method";
    return false;
  }
  if (population) {  // its rates are `fit`'s, checked above
    PopulationOptions p = *population;
    p.guess = f.guess;
    p.lapse = f.lapse;
    if (!p.IsValid(why)) return false;
  }
  return true;
}

std::string AnalysisSummary::BriefReport() const {
  std::ostringstream s;
  s << "input: " << InputKindName(input.kind) << ", " << input.files.size()
    << " file(s), " << input.observers.size() << " observer(s)\n";
  for (const GroupFit& g : fits) {
    s << "observer " << g.data.observer;
    for (size_t i = 0; i < g.data.condition.size(); ++i) {
      s << ", " << input.condition_columns[i] << " = " << g.data.condition[i];
    }
    s << "\n" << g.fit.BriefReport();
  }
  for (const ScalingResult& r : scaling) {
    s << ScalingMethodName(r.method) << ":";
    for (const ScaleValue& v : r.items) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.6g", v.value.value.value_or(0.0));
      s << " " << v.item << " " << buf;
    }
    s << "\n";
  }
  for (const PopulationResult& p : population) {
    for (size_t i = 0; i < p.condition.size(); ++i) {
      s << (i ? ", " : "") << input.condition_columns[i] << " = "
        << p.condition[i] << (i + 1 == p.condition.size() ? ": " : "");
    }
    s << p.fit.BriefReport();
  }
  for (const std::string& w : warnings) s << "warning: " << w << "\n";
  return s.str();
}

bool RunAnalysis(const AnalysisOptions& options, AnalysisSummary* summary,
                 std::string* error) {
  if (!options.IsValid(error)) return false;
  *summary = AnalysisSummary();
  if (!ReadInputs(options.input, options.inputs, &summary->input, error)) {
    return false;
  }
  const InputData& in = summary->input;
  summary->warnings = in.warnings;
  PsychometricFitOptions fo = options.fit;
  const bool trials = in.kind == InputKind::kTrialLog;
  fo.guess = options.guess.value_or(trials ? RateOption{false, 0.5, 0.0, 0.5}
                                           : RateOption{false, 0.0, 0.0, 0.5});
  fo.lapse = options.lapse.value_or(trials ? RateOption{true, 0.0, 0.0, 0.06}
                                           : RateOption{false, 0.0, 0.0, 0.06});
  if (!fo.IsValid(error)) return false;
  summary->fit_options = fo;
  if (in.kind == InputKind::kPaired) {
    for (ScalingMethod method : options.scaling) {
      ScalingOptions so;
      so.method = method;
      so.bootstrap = fo.bootstrap;
      so.seed = fo.seed;
      so.threads = fo.threads;
      so.ci_level = fo.ci_level;
      summary->scaling.push_back(FitScaling(so, in.pairs));
      for (const std::string& w : summary->scaling.back().warnings) {
        summary->warnings.push_back(std::string(ScalingMethodName(method)) +
                                    ": " + w);
      }
    }
  } else {
    for (size_t g = 0; g < in.groups.size(); ++g) {
      PsychometricFitOptions go = fo;
      go.stream = g;
      GroupFit gf;
      gf.data = in.groups[g];
      gf.fit = FitPsychometric(go, gf.data.curves);
      summary->fits.push_back(std::move(gf));
    }
    summary->group = Summarise(summary->fits);
    // The population model across observers (population_report.cc).
    if (!internal::FitPopulations(options, fo, summary, error)) return false;
  }
  return WriteAnalysisOutputs(options, summary, error);
}

}  // namespace relief::analysis
