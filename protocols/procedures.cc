#include "relief/protocols/procedures.h"

#include <algorithm>
#include <cmath>

#include "relief/base/check.h"

namespace relief::protocols {

std::string_view ProcedureEndName(ProcedureEnd end) {
  switch (end) {
    case ProcedureEnd::kRunning:
      return "running";
    case ProcedureEnd::kMaxTrials:
      return "max_trials";
    case ProcedureEnd::kReversals:
      return "reversals";
    case ProcedureEnd::kPrecision:
      return "precision";
  }
  return "running";
}

bool UpDownStaircase::Options::IsValid(std::string* why) const {
  auto fail = [why](const char* what) {
    if (why) *why = what;
    return false;
  };
  if (!(min < max)) return fail("min must be below max");
  if (!(start >= min && start <= max)) return fail("start outside [min, max]");
  if (up < 1 || down < 1) return fail("up and down must be >= 1");
  if (step_sizes.empty()) return fail("no step sizes");
  for (double s : step_sizes) {
    if (!(s > 0) || !std::isfinite(s)) return fail("step sizes must be > 0");
  }
  if (step_type != StepType::kLinear && !(min > 0)) {
    return fail("multiplicative steps need min > 0");
  }
  if (max_trials < 1) return fail("max_trials must be >= 1");
  if (min_trials < 0 || max_reversals < 0) return fail("negative count");
  if (!(guess_rate >= 0 && guess_rate < 1))
    return fail("guess rate not in [0, 1)");
  return true;
}

UpDownStaircase::UpDownStaircase(const Options& options)
    : options_(options), level_(options.start) {
  std::string why;
  RELIEF_CHECK(options_.IsValid(&why), why);
}

ProcedureEnd UpDownStaircase::end() const {
  if (trials_ >= options_.max_trials) return ProcedureEnd::kMaxTrials;
  if (options_.max_reversals > 0 && reversals() >= options_.max_reversals &&
      trials_ >= options_.min_trials) {
    return ProcedureEnd::kReversals;
  }
  return ProcedureEnd::kRunning;
}

std::optional<double> UpDownStaircase::Next() const {
  if (end() != ProcedureEnd::kRunning) return std::nullopt;
  return level_;
}

void UpDownStaircase::AddResponse(double level, bool chose_test) {
  if (end() != ProcedureEnd::kRunning) return;
  ++trials_;
  level_ = std::clamp(level, options_.min, options_.max);
  int direction = 0;
  if (chose_test) {
    run_reference_ = 0;
    if (++run_test_ >= options_.down) {
      direction = -1;
      run_test_ = 0;
    }
  } else {
    run_test_ = 0;
    if (++run_reference_ >= options_.up) {
      direction = +1;
      run_reference_ = 0;
    }
  }
  if (direction == 0) return;
  if (direction_ != 0 && direction != direction_) {
    reversal_levels_.push_back(level_);
  }
  direction_ = direction;
  const size_t index =
      std::min(reversal_levels_.size(), options_.step_sizes.size() - 1);
  const double step = options_.step_sizes[index];
  switch (options_.step_type) {
    case StepType::kLinear:
      level_ += direction * step;
      break;
    case StepType::kLog:
      level_ *= std::pow(10.0, direction * step);
      break;
    case StepType::kDecibel:
      level_ *= std::pow(10.0, direction * step / 20.0);
      break;
  }
  level_ = std::clamp(level_, options_.min, options_.max);
}

bool QuestProcedure::Options::IsValid(std::string* why) const {
  auto fail = [why](const char* what) {
    if (why) *why = what;
    return false;
  };
  if (!(min >= 0 && min < max && max <= 1))
    return fail("need 0 <= min < max <= 1");
  if (!(prior_sd > 0) || !std::isfinite(prior_mean)) return fail("bad prior");
  if (grid_points < 2) return fail("grid_points must be >= 2");
  if (!(beta > 0)) return fail("beta must be > 0");
  if (!(lapse >= 0 && guess_rate >= 0 && guess_rate + lapse < 1)) {
    return fail("need guess, lapse >= 0 and guess + lapse < 1");
  }
  if (max_trials < 1 || min_trials < 0) return fail("bad trial counts");
  if (!(stop_sd >= 0)) return fail("stop_sd must be >= 0");
  return true;
}

QuestProcedure::QuestProcedure(const Options& options) : options_(options) {
  std::string why;
  RELIEF_CHECK(options_.IsValid(&why), why);
  const int n = options_.grid_points;
  grid_.resize(static_cast<size_t>(n));
  log_posterior_.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double t =
        options_.min + (options_.max - options_.min) * (i + 0.5) / n;
    const double z = (t - options_.prior_mean) / options_.prior_sd;
    grid_[static_cast<size_t>(i)] = t;
    log_posterior_[static_cast<size_t>(i)] = -0.5 * z * z;
  }
}

std::vector<double> QuestProcedure::Posterior() const {
  const double top =
      *std::max_element(log_posterior_.begin(), log_posterior_.end());
  std::vector<double> w(log_posterior_.size());
  double sum = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    w[i] = std::exp(log_posterior_[i] - top);
    sum += w[i];
  }
  for (double& x : w) x /= sum;
  return w;
}

double QuestProcedure::posterior_mean() const {
  const std::vector<double> w = Posterior();
  double mean = 0;
  for (size_t i = 0; i < w.size(); ++i) mean += w[i] * grid_[i];
  return mean;
}

double QuestProcedure::posterior_mode() const {
  const auto it =
      std::max_element(log_posterior_.begin(), log_posterior_.end());
  return grid_[static_cast<size_t>(it - log_posterior_.begin())];
}

double QuestProcedure::posterior_sd() const {
  const std::vector<double> w = Posterior();
  const double mean = posterior_mean();
  double var = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    var += w[i] * (grid_[i] - mean) * (grid_[i] - mean);
  }
  return std::sqrt(var);
}

ProcedureEnd QuestProcedure::end() const {
  if (trials_ >= options_.max_trials) return ProcedureEnd::kMaxTrials;
  if (options_.stop_sd > 0 && trials_ >= options_.min_trials &&
      posterior_sd() < options_.stop_sd) {
    return ProcedureEnd::kPrecision;
  }
  return ProcedureEnd::kRunning;
}

std::optional<double> QuestProcedure::Next() const {
  if (end() != ProcedureEnd::kRunning) return std::nullopt;
  const double level = options_.placement == QuestPlacement::kMode
                           ? posterior_mode()
                           : posterior_mean();
  return std::clamp(level, options_.min, options_.max);
}

void QuestProcedure::AddResponse(double level, bool chose_test) {
  if (end() != ProcedureEnd::kRunning) return;
  ++trials_;
  for (size_t i = 0; i < grid_.size(); ++i) {
    const double alpha =
        analysis::AlphaForThreshold(options_.family, grid_[i], options_.beta);
    double p = analysis::Psi(options_.family, level, alpha, options_.beta,
                             options_.guess_rate, options_.lapse);
    p = std::clamp(p, 1e-12, 1.0 - 1e-12);
    log_posterior_[i] += std::log(chose_test ? p : 1.0 - p);
  }
}

std::unique_ptr<AdaptiveProcedure> MakeProcedure(const Protocol& p,
                                                 double start) {
  const StaircaseSettings& sc = p.staircase;
  if (sc.method == StaircaseMethod::kQuest) {
    QuestProcedure::Options o;
    o.prior_mean = start;
    o.prior_sd = sc.prior_sd;
    o.min = sc.min;
    o.max = sc.max;
    o.grid_points = sc.grid_points;
    o.family = analysis::ParseFamily(sc.quest_family)
                   .value_or(analysis::Family::kWeibull);
    o.beta = sc.quest_beta;
    o.lapse = sc.quest_lapse;
    o.guess_rate = p.guess_rate;
    o.placement = sc.placement;
    o.max_trials = sc.max_trials;
    o.min_trials = sc.min_trials;
    o.stop_sd = sc.stop_sd;
    return std::make_unique<QuestProcedure>(o);
  }
  UpDownStaircase::Options o;
  o.start = start;
  o.min = sc.min;
  o.max = sc.max;
  o.up = sc.up;
  o.down = sc.down;
  o.step_sizes = sc.step_sizes;
  o.step_type = sc.step_type;
  o.max_trials = sc.max_trials;
  o.min_trials = sc.min_trials;
  o.max_reversals = sc.max_reversals;
  o.guess_rate = p.guess_rate;
  return std::make_unique<UpDownStaircase>(o);
}

}  // namespace relief::protocols
