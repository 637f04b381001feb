#include "relief/protocols/observers.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "internal/random.h"
#include "relief/base/format.h"
#include "relief/base/status.h"
#include "relief/base/text.h"

namespace relief::protocols {

using stimuli::Mode;
using stimuli::ParseMode;
namespace {

// Streams of the counter-based uniforms.
constexpr uint64_t kDecisionStream = 1;
constexpr uint64_t kLapseStream = 2;
constexpr uint64_t kGuessStream = 3;
constexpr uint64_t kNoiseStream = 4;  // and 5, 6, 7 for the normals

std::string Quote(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  out.push_back('\'');
  out.append(s);
  out.push_back('\'');
  return out;
}

double StandardNormal(uint64_t seed, int observer, int trial, uint64_t stream) {
  // Box-Muller; 1 - u is in (0, 1], so the log is finite.
  const double u1 = CounterUniform(seed, observer, trial, stream);
  const double u2 = CounterUniform(seed, observer, trial, stream + 1);
  return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace

double CounterUniform(uint64_t seed, int observer_index, int trial_number,
                      uint64_t stream) {
  return internal::UnitInterval(
      internal::CombineKeys({seed, static_cast<uint64_t>(observer_index),
                             static_cast<uint64_t>(trial_number), stream}));
}

namespace {

// The keys a model takes.
std::vector<std::string> AllowedKeys(bool psychometric) {
  std::vector<std::string> allowed = {"lapse", "seed", "realtime", "rt"};
  if (psychometric) {
    for (const char* key :
         {"family", "alpha", "beta", "kappa", "k", "guess", "x_warp",
          "x_diffuse", "x_blackshot", "x_physical"}) {
      allowed.emplace_back(key);
    }
  } else {
    allowed.emplace_back("noise");
  }
  return allowed;
}

// `value` of `key` as a number in the interval from lo to hi (open or
// closed at each end); the error is "KEY=VALUE: ...".
Result<double> Number(const std::string& key, const std::string& value,
                      double lo, double hi, bool lo_open, bool hi_open) {
  const std::optional<double> v = ::relief::ParseDouble(value);
  if (!v) return Status::InvalidInput(key + "=" + value + ": not a number");
  const bool ok =
      (lo_open ? *v > lo : *v >= lo) && (hi_open ? *v < hi : *v <= hi);
  if (!ok) {
    return Status::InvalidInput(
        key + "=" + value + ": must be in " + (lo_open ? "(" : "[") +
        ::relief::FormatNumber(lo) + ", " + ::relief::FormatNumber(hi) +
        (hi_open ? ")" : "]"));
  }
  return *v;
}

// Sets `key` (one of AllowedKeys) of `m` from `value`.
Status SetModelKey(const std::string& key, const std::string& value,
                   ObserverModel* m) {
  if (key == "family") {
    const auto family = analysis::ParseFamily(value);
    if (!family) {
      return Status::InvalidInput(
          "family=" + value + ": must be normal, logistic, weibull or gumbel");
    }
    m->family = *family;
  } else if (key == "alpha") {
    RELIEF_ASSIGN_OR_RETURN(m->alpha,
                            Number(key, value, -1e6, 1e6, false, false));
  } else if (key == "beta") {
    RELIEF_ASSIGN_OR_RETURN(m->beta, Number(key, value, 0, 1e6, true, false));
  } else if (key == "kappa") {
    RELIEF_ASSIGN_OR_RETURN(m->kappa, Number(key, value, 0, 1e6, true, false));
  } else if (key == "k") {
    RELIEF_ASSIGN_OR_RETURN(m->k, Number(key, value, -100, 100, false, false));
  } else if (key == "guess") {
    RELIEF_ASSIGN_OR_RETURN(m->guess, Number(key, value, 0, 1, false, true));
  } else if (key.rfind("x_", 0) == 0) {
    RELIEF_ASSIGN_OR_RETURN(m->x_of_mode[*ParseMode(key.substr(2))],
                            Number(key, value, -1e6, 1e6, false, false));
  } else if (key == "noise") {
    RELIEF_ASSIGN_OR_RETURN(m->noise, Number(key, value, 0, 1e6, false, false));
  } else if (key == "lapse") {
    RELIEF_ASSIGN_OR_RETURN(m->lapse, Number(key, value, 0, 1, false, true));
  } else if (key == "seed") {
    const auto v = ::relief::ParseInteger(value);
    if (!v || *v < 0) {
      return Status::InvalidInput("seed=" + value +
                                  ": must be a whole number >= 0");
    }
    m->seed = static_cast<uint64_t>(*v);
  } else if (key == "realtime") {
    if (value == "true") {
      m->realtime = true;
    } else if (value == "false") {
      m->realtime = false;
    } else {
      return Status::InvalidInput("realtime=" + value +
                                  ": must be true or false");
    }
  } else if (key == "rt") {
    RELIEF_ASSIGN_OR_RETURN(m->response_time_s,
                            Number(key, value, 0, 3600, true, false));
  }
  return Status::Ok();
}

// The psychometric model's keys together: beta, and alpha or the tan-power
// law, and a guess and lapse rate that leave room for the curve.
Status CheckPsychometricModel(const ObserverModel& m,
                              const std::set<std::string>& seen) {
  if (seen.count("beta") == 0) {
    return Status::InvalidInput(
        "the psychometric model needs beta= (the family's spread)");
  }
  const bool has_alpha = seen.count("alpha") != 0;
  const bool has_law = seen.count("kappa") != 0 || seen.count("k") != 0;
  if (has_alpha && has_law) {
    return Status::InvalidInput(
        "give alpha= or kappa= and k= (the tan-power law), not both");
  }
  if (!has_alpha && !has_law) {
    return Status::InvalidInput(
        "the psychometric model needs alpha= or kappa= and k=");
  }
  if (has_law && (!m.kappa || !m.k)) {
    return Status::InvalidInput("the tan-power law needs both kappa= and k=");
  }
  if (m.alpha && m.family == analysis::Family::kWeibull && *m.alpha <= 0) {
    return Status::InvalidInput("alpha=" + ::relief::FormatNumber(*m.alpha) +
                                ": must be > 0 for the weibull family");
  }
  const double guess = m.guess.value_or(0);
  if (guess + m.lapse >= 1) {
    return Status::InvalidInput("guess + lapse must be below 1");
  }
  return Status::Ok();
}

}  // namespace

ModelParse ParseObserverModel(std::string_view spec) {
  ModelParse result;
  auto fail = [&result](std::string message) {
    result.error = std::move(message);
    return result;
  };
  ObserverModel m;
  m.text = std::string(spec);
  const size_t colon = spec.find(':');
  const std::string_view name = spec.substr(0, colon);
  if (name == "psychometric") {
    m.kind = ObserverModel::Kind::kPsychometric;
  } else if (name == "contrast") {
    m.kind = ObserverModel::Kind::kContrast;
  } else {
    return fail("unknown model " + Quote(name) +
                " (expected psychometric:KEY=VALUE,... or "
                "contrast:KEY=VALUE,...)");
  }
  const bool psychometric = m.kind == ObserverModel::Kind::kPsychometric;
  const std::vector<std::string> allowed = AllowedKeys(psychometric);
  std::string allowed_text;
  for (const std::string& a : allowed) {
    allowed_text += (allowed_text.empty() ? "" : ", ") + a;
  }
  std::set<std::string> seen;
  const std::string rest = colon == std::string_view::npos
                               ? ""
                               : std::string(spec.substr(colon + 1));
  if (!rest.empty()) {
    for (const std::string& item : ::relief::Split(rest, ',')) {
      const size_t eq = item.find('=');
      if (eq == std::string::npos || eq == 0) {
        return fail("expected KEY=VALUE, got " + Quote(item));
      }
      const std::string key = item.substr(0, eq);
      const std::string value = item.substr(eq + 1);
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        return fail("unknown key " + Quote(key) + " for the " +
                    std::string(name) + " model (keys: " + allowed_text + ")");
      }
      if (!seen.insert(key).second) {
        return fail("key " + Quote(key) + " given twice");
      }
      if (const Status set = SetModelKey(key, value, &m); !set.ok()) {
        return fail(set.message());
      }
    }
  }
  if (psychometric) {
    if (const Status ok = CheckPsychometricModel(m, seen); !ok.ok()) {
      return fail(ok.message());
    }
  }
  result.model = m;
  return result;
}

PsychometricObserver::PsychometricObserver(const ObserverModel& model,
                                           double design_guess_rate,
                                           int observer_index)
    : model_(model),
      guess_(model.guess.value_or(design_guess_rate)),
      observer_index_(observer_index) {}

double PsychometricObserver::X(const StimulusSpec& spec) const {
  if (spec.mode == Mode::k25D) return spec.s;
  const auto it = model_.x_of_mode.find(spec.mode);
  return it == model_.x_of_mode.end() ? 0.0 : it->second;
}

double PsychometricObserver::Probability(const Trial& trial) const {
  const double x = X(trial.test) - X(trial.reference);
  double alpha = 0;
  if (model_.alpha) {
    alpha = *model_.alpha;
  } else {
    const double threshold = analysis::TanPowerThreshold(
        *model_.kappa, *model_.k, trial.test.theta_deg);
    alpha = analysis::AlphaForThreshold(model_.family, threshold, model_.beta);
  }
  const double lapse = std::min(model_.lapse, 1.0 - guess_);
  const double p =
      analysis::Psi(model_.family, x, alpha, model_.beta, guess_, lapse);
  return std::isfinite(p) ? std::clamp(p, 0.0, 1.0) : guess_;
}

SimulatedDecision PsychometricObserver::Decide(const Trial& trial) {
  SimulatedDecision d;
  const double u = CounterUniform(model_.seed, observer_index_, trial.number,
                                  kDecisionStream);
  d.chose_test = u < Probability(trial);
  return d;
}

ContrastObserver::ContrastObserver(const ObserverModel& model,
                                   int observer_index, StimulusMeasure* measure)
    : model_(model), observer_index_(observer_index), measure_(measure) {}

SimulatedDecision ContrastObserver::Decide(const Trial& trial) {
  SimulatedDecision d;
  d.test_contrast = measure_->Contrast(trial.test);
  d.reference_contrast = measure_->Contrast(trial.reference);
  const uint64_t seed = model_.seed;
  const int n = trial.number;
  const bool guess_now =
      CounterUniform(seed, observer_index_, n, kLapseStream) < model_.lapse;
  const bool coin =
      CounterUniform(seed, observer_index_, n, kGuessStream) < 0.5;
  if (guess_now || !d.test_contrast || !d.reference_contrast) {
    d.chose_test = coin;
    return d;
  }
  const double test =
      *d.test_contrast +
      model_.noise * StandardNormal(seed, observer_index_, n, kNoiseStream);
  const double reference =
      *d.reference_contrast +
      model_.noise * StandardNormal(seed, observer_index_, n, kNoiseStream + 2);
  d.chose_test = test == reference ? coin : test > reference;
  return d;
}

ObserverMake MakeObserver(const ObserverModel& model, const Protocol& protocol,
                          int observer_index, StimulusMeasure* measure) {
  ObserverMake out;
  if (model.kind == ObserverModel::Kind::kContrast) {
    if (measure == nullptr) {
      out.error =
          "the contrast model judges rendered stimuli, and this relief has "
          "no renderer to measure them with yet (use the psychometric model)";
      return out;
    }
    out.observer =
        std::make_unique<ContrastObserver>(model, observer_index, measure);
    return out;
  }
  if (model.kappa) {
    for (double theta : protocol.factors.theta_deg) {
      if (!(theta > 0 && theta < 90)) {
        out.error =
            "kappa=/k= (the tan-power law) needs every theta_deg in "
            "(0, 90); the protocol has " +
            ::relief::FormatNumber(theta);
        return out;
      }
    }
  }
  const double guess = model.guess.value_or(protocol.guess_rate);
  if (guess + model.lapse >= 1) {
    out.error = "guess (" + ::relief::FormatNumber(guess) + ") + lapse (" +
                ::relief::FormatNumber(model.lapse) + ") must be below 1";
    return out;
  }
  out.observer = std::make_unique<PsychometricObserver>(
      model, protocol.guess_rate, observer_index);
  return out;
}

int SimulatedWaitFrames(const ObserverModel& model, int frames) {
  if (frames <= 0) return 0;
  return model.realtime ? frames : 1;
}

SimulatedResponseTiming SimulatedResponse(const ObserverModel& model,
                                          const TrialTiming& timing) {
  const double frame = 1.0 / timing.refresh_hz;
  SimulatedResponseTiming t;
  t.response_time_s = model.realtime ? model.response_time_s : frame;
  t.timeout_s =
      SimulatedWaitFrames(model, timing.response_timeout_frames) * frame;
  t.times_out =
      timing.response_timeout_frames > 0 && t.response_time_s > t.timeout_s;
  return t;
}

}  // namespace relief::protocols
