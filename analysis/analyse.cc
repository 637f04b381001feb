#include "relief/analysis/analyse.h"

#include <openssl/evp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include "internal/population_report.h"
#include "relief/base/format.h"

namespace relief::analysis {
namespace {

bool Cancelled(const AnalysisOptions& o) {
  return o.cancel != nullptr && o.cancel->load(std::memory_order_relaxed);
}

// SHA-256 of a file as 64 hex digits; empty when it cannot be read.
std::string Sha256OfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(),
                                                              EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) {
    return "";
  }
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (in.gcount() > 0 &&
        EVP_DigestUpdate(ctx.get(), buf.data(), in.gcount()) != 1) {
      return "";
    }
  }
  if (in.bad()) return "";
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_DigestFinal_ex(ctx.get(), digest, &len) != 1) return "";
  static const char* kHex = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < len; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

// Mean, SD and SEM of the included values.
void AddStatistic(std::vector<GroupStatistic>* out, GroupStatistic s,
                  const std::vector<double>& values) {
  s.n_observers = static_cast<int>(values.size());
  if (values.empty() && s.n_excluded == 0) return;
  if (!values.empty()) {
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
  }
  out->push_back(std::move(s));
}

// An estimate enters a group summary only when it was estimated (not
// fixed), is away from its bounds, its model converged and its interval (if
// one was computed) is bounded on both sides: a value at a bound is where
// the optimiser stopped, and one whose interval is unbounded is not
// determined by the data (a flat observer's threshold anywhere above the
// levels fits as well), so neither is a measurement to average.
bool Usable(const Estimate& e, const ModelFit& m) {
  const bool bounded = e.interval == IntervalKind::kNone ||
                       (e.lo.has_value() && e.hi.has_value());
  return e.value && e.free && !e.at_bound && m.converged && bounded;
}

// Means and between-observer spreads per condition, model and angle, in
// one pass over the fits (linear in observers x angles).
std::vector<GroupStatistic> Summarise(const std::vector<GroupFit>& fits) {
  std::vector<GroupStatistic> out;
  std::map<std::vector<std::string>, std::vector<const GroupFit*>> by_cond;
  std::vector<std::vector<std::string>> order;
  for (const GroupFit& g : fits) {
    if (!by_cond.count(g.data.condition)) order.push_back(g.data.condition);
    by_cond[g.data.condition].push_back(&g);
  }
  const char* names[] = {"threshold", "slope", "beta", "lapse"};
  for (const auto& cond : order) {
    const auto& members = by_cond[cond];
    if (members.size() < 2) continue;
    for (const ModelFit& proto : members.front()->fit.models) {
      const ThetaModel model = proto.model;
      struct Cell {
        std::vector<double> values[4];
        int excluded[4] = {0, 0, 0, 0};
        int outside = 0;
      };
      std::vector<std::optional<double>> thetas;  // first-seen order
      std::map<std::optional<double>, Cell> cells;
      for (const GroupFit* g : members) {
        const ModelFit* m = g->fit.Find(model);
        if (!m || !m->fitted) continue;
        for (const CurveFit& c : m->curves) {
          auto [it, inserted] = cells.try_emplace(c.theta_deg);
          if (inserted) thetas.push_back(c.theta_deg);
          Cell& cell = it->second;
          const Estimate* es[] = {&c.threshold, &c.slope, &c.beta, &c.lapse};
          for (int q = 0; q < 4; ++q) {
            if (q == 3 && !es[q]->free && !es[q]->at_bound) continue;  // fixed
            if (Usable(*es[q], *m)) {
              cell.values[q].push_back(*es[q]->value);
              if (q == 0 &&
                  (*es[q]->value > c.x_max || *es[q]->value < c.x_min)) {
                ++cell.outside;
              }
            } else {
              ++cell.excluded[q];
            }
          }
        }
      }
      for (const auto& theta : thetas) {
        const Cell& cell = cells[theta];
        for (int q = 0; q < 4; ++q) {
          GroupStatistic s;
          s.model = model;
          s.condition = cond;
          s.theta_deg = theta;
          s.quantity = names[q];
          s.n_excluded = cell.excluded[q];
          if (q == 0) s.n_outside_levels = cell.outside;
          AddStatistic(&out, s, cell.values[q]);
        }
      }
      if (model == ThetaModel::kTanPower) {
        for (const char* q : {"kappa", "k"}) {
          std::vector<double> values;
          int excluded = 0;
          for (const GroupFit* g : members) {
            const ModelFit* m = g->fit.Find(model);
            if (!m || !m->fitted) continue;
            const Estimate& e = std::string(q) == "k" ? m->k : m->kappa;
            if (Usable(e, *m)) {
              values.push_back(*e.value);
            } else {
              ++excluded;
            }
          }
          GroupStatistic s;
          s.model = model;
          s.condition = cond;
          s.quantity = q;
          s.n_excluded = excluded;
          AddStatistic(&out, s, values);
        }
      }
    }
  }
  return out;
}

// Refuses options that do not apply to the kind of input read.
Status CheckOptionsApply(const AnalysisOptions& options, const InputData& in) {
  const bool paired = in.kind == InputKind::kPaired;
  if (paired && options.psychometric_given) {
    return Status::InvalidInput(
        "the input is paired comparisons: --family, --model, --prior, "
        "--guess, --lapse, --overdispersion and --criterion apply to "
        "psychometric data only");
  }
  if (!paired && options.scaling_given) {
    return Status::InvalidInput(
        "--scaling applies to paired-comparison inputs only; the input is " +
        std::string(InputKindName(in.kind)));
  }
  return Status::Ok();
}

// The fit options with the defaults that depend on the kind of input:
// family, guess and lapse rates (docs/ANALYSIS.md "Models").
PsychometricFitOptions FitOptionsFor(const AnalysisOptions& options,
                                     InputKind kind) {
  PsychometricFitOptions fo = options.fit;
  const bool trials = kind == InputKind::kTrialLog;
  fo.family =
      options.family.value_or(trials ? Family::kWeibull : Family::kNormal);
  fo.guess = options.guess.value_or(trials ? RateOption{false, 0.5, 0.0, 0.5}
                                           : RateOption{false, 0.0, 0.0, 0.5});
  fo.lapse = options.lapse.value_or(trials ? RateOption{true, 0.0, 0.0, 0.06}
                                           : RateOption{false, 0.0, 0.0, 0.06});
  fo.cancel = options.cancel;
  return fo;
}

// Every scaling method on the paired comparisons; their warnings, named by
// method, join the summary's.
void FitScalings(const AnalysisOptions& options,
                 const PsychometricFitOptions& fo, AnalysisSummary* summary) {
  for (ScalingMethod method : options.scaling) {
    ScalingOptions so;
    so.method = method;
    so.bootstrap = fo.bootstrap;
    so.seed = fo.seed;
    so.threads = fo.threads;
    so.ci_level = fo.ci_level;
    summary->scaling.push_back(FitScaling(so, summary->input.pairs));
    for (const std::string& w : summary->scaling.back().warnings) {
      summary->warnings.push_back(std::string(ScalingMethodName(method)) +
                                  ": " + w);
    }
  }
}

// Point estimates of every group first, then the bootstraps: a cancelled
// bootstrap keeps every estimate. The fitters made go to *fitters (fewer
// than the groups when cancelled); the bootstraps run only when no point
// estimate failed. Returns the latest failure, else Ok.
Status FitGroups(const AnalysisOptions& options,
                 const PsychometricFitOptions& fo, const InputData& in,
                 std::vector<std::unique_ptr<PsychometricFitter>>* fitters) {
  Status status;
  for (size_t g = 0; g < in.groups.size(); ++g) {
    if (Cancelled(options)) {
      status = Status::Cancelled("cancelled");
      break;
    }
    PsychometricFitOptions go = fo;
    go.stream = g;
    fitters->push_back(
        std::make_unique<PsychometricFitter>(go, in.groups[g].curves));
    const Status s = fitters->back()->Fit();
    if (!s.ok()) status = s;
  }
  for (auto& f : *fitters) {
    if (!status.ok()) break;
    const Status s = f->Bootstrap();
    if (!s.ok()) status = s;
  }
  return status;
}

// The group statistics across observers, with a warning for each that
// left observers out.
void SummariseGroups(AnalysisSummary* summary) {
  summary->group = Summarise(summary->fits);
  for (const GroupStatistic& g : summary->group) {
    if (g.n_excluded > 0) {
      summary->warnings.push_back(
          "group " + std::string(ThetaModelName(g.model)) + " " + g.quantity +
          (g.theta_deg ? " at " + FormatSignificant(*g.theta_deg, 4) + " deg"
                       : std::string()) +
          ": " + std::to_string(g.n_excluded) +
          " observer(s) left out (estimate at a bound, not converged, "
          "undefined or not bounded by the data)");
    }
  }
}

// The psychometric fits of every group, the group statistics and, when
// the fits finished, the population model. *status is the fits' own
// (cancelled or not; the outputs are written either way); the returned
// status fails only when the population model cannot be fitted.
Status AnalysePsychometric(const AnalysisOptions& options,
                           PsychometricFitOptions fo, AnalysisSummary* summary,
                           Status* status) {
  const InputData& in = summary->input;
  const int64_t total = static_cast<int64_t>(in.groups.size()) *
                        static_cast<int64_t>(fo.models.size()) * fo.bootstrap;
  std::atomic<int64_t> done{0};
  std::mutex progress_mu;
  fo.on_replicate = [&] {
    const int64_t d = ++done;
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mu);
      options.progress(d, total);
    }
  };
  std::vector<std::unique_ptr<PsychometricFitter>> fitters;
  *status = FitGroups(options, fo, in, &fitters);
  if (options.progress && total > 0 && status->ok()) {
    options.progress(total, total);
  }
  for (size_t g = 0; g < fitters.size(); ++g) {
    GroupFit gf;
    gf.data = in.groups[g];
    gf.fit = fitters[g]->summary();
    summary->fits.push_back(std::move(gf));
  }
  SummariseGroups(summary);
  if (!status->ok()) {
    const size_t fitted = fitters.size();
    summary->cancelled =
        "interrupted: point estimates of " + std::to_string(fitted) + " of " +
        std::to_string(in.groups.size()) + " data set(s)" +
        (fo.bootstrap > 0 ? "; the bootstrap did not finish" : "");
    summary->warnings.push_back(summary->cancelled);
    return Status::Ok();
  }
  // The population model across observers (population_report.cc).
  std::string error;
  if (!internal::FitPopulations(options, fo, summary, &error)) {
    return Status::InvalidInput(error);
  }
  return Status::Ok();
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
    << " file(s), " << input.observers.size() << " observer(s)";
  if (input.kind != InputKind::kPaired) {
    s << "; " << FamilyName(fit_options.family) << ", "
      << (fit_options.prior.enabled
              ? "maximum a posteriori (prior: " + fit_options.prior.source +
                    "), posterior intervals"
              : std::string("maximum likelihood, profile-likelihood "
                            "intervals"));
  }
  s << "\n";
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
      s << " " << v.item << " "
        << FormatSignificant(v.value.value.value_or(0.0), 6);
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

Status RunAnalysis(const AnalysisOptions& options, AnalysisSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) return Status::InvalidInput(why);
  *summary = AnalysisSummary();
  std::string error;
  if (!ReadInputs(options.input, options.inputs, &summary->input, &error)) {
    return Status::InvalidInput(error);
  }
  for (const auto& [path, kind] : summary->input.files) {
    summary->input_hashes.push_back({path, Sha256OfFile(path)});
  }
  const InputData& in = summary->input;
  summary->warnings = in.warnings;
  RELIEF_RETURN_IF_ERROR(CheckOptionsApply(options, in));
  const PsychometricFitOptions fo = FitOptionsFor(options, in.kind);
  if (!fo.IsValid(&why)) return Status::InvalidInput(why);
  summary->fit_options = fo;
  Status status;
  if (in.kind == InputKind::kPaired) {
    FitScalings(options, fo, summary);
  } else {
    RELIEF_RETURN_IF_ERROR(AnalysePsychometric(options, fo, summary, &status));
  }
  const Status written = WriteAnalysisOutputs(options, summary);
  if (!written.ok()) return written;
  if (!status.ok()) return Status::Cancelled(summary->cancelled);
  return Status::Ok();
}

}  // namespace relief::analysis
