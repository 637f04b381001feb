// Simulated observers (protocols/README.md "Simulated observers"), named
// on the command line as
// `MODEL:key=value,...`:
//
//   psychometric:family=weibull,kappa=0.05,k=1,beta=3,lapse=0.02,seed=7
//   contrast:noise=0.1,seed=7
//
// A simulated response is a deterministic function of (model seed, observer
// index, trial number): a counter-based hash (SplitMix64 of the combined
// key) gives the uniforms, so a resumed simulated session equals an
// uninterrupted one. protocols/README.md lists every key.
#ifndef RELIEF_PROTOCOLS_OBSERVERS_H_
#define RELIEF_PROTOCOLS_OBSERVERS_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "relief/analysis/psychometric_function.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/stimulus_spec.h"
#include "relief/protocols/trial.h"

namespace relief::protocols {

/// A parsed model spec.
struct ObserverModel {
  enum class Kind { kPsychometric, kContrast };
  Kind kind = Kind::kPsychometric;
  std::string text;  // the spec as given
  // psychometric
  analysis::Family family = analysis::Family::kWeibull;
  std::optional<double> alpha;  // the family's alpha, or:
  std::optional<double> kappa;  // tan-power law threshold(θ) = κ·tan(θ)^(−k)
  std::optional<double> k;
  double beta = 0;              // > 0, required
  std::optional<double> guess;  // default: the protocol's design.guess_rate
  /// The x of a non-2.5d stimulus (x_warp, x_diffuse, x_blackshot,
  /// x_physical); a 2.5d stimulus's x is its s. Default 0.
  std::map<stimuli::Mode, double> x_of_mode;
  // contrast
  double noise = 0.1;  // SD of the internal noise on each contrast, >= 0
  // both
  double lapse = 0;  // in [0, 1): chance of a random response
  uint64_t seed = 1;
  bool realtime = true;          // false: every wait lasts one frame
  double response_time_s = 0.5;  // `rt`: from the last onset, seconds, > 0
};

struct ModelParse {
  std::optional<ObserverModel> model;
  std::string error;  // one line naming the key or value, when not parsed
};

/// Parses a model spec; never throws.
ModelParse ParseObserverModel(std::string_view spec);

/// Measures rendered stimuli for the image-computable observer. The app
/// implements it with the renderer (relief::stimuli); tests use a fake.
class StimulusMeasure {
 public:
  virtual ~StimulusMeasure() = default;
  /// The texture contrast (p95 − p5) / (2·p50) (docs/STIMULI.md
  /// "Statistics") over the object's
  /// pixels of `spec` rendered; nullopt when undefined (p50 = 0) or when the
  /// stimulus cannot be rendered.
  virtual std::optional<double> Contrast(const StimulusSpec& spec) = 0;
};

/// What a simulated observer did on one trial.
struct SimulatedDecision {
  bool chose_test = false;
  std::optional<double> test_contrast;  // set by image-computable observers
  std::optional<double> reference_contrast;
};

class SimulatedObserver {
 public:
  virtual ~SimulatedObserver() = default;
  /// Decides `trial`; a deterministic function of the model seed, the
  /// observer index and trial.number (and, for contrast observers, of the
  /// measured contrasts).
  virtual SimulatedDecision Decide(const Trial& trial) = 0;
};

/// The psychometric observer: P(chose test) = Ψ(x) (docs/ANALYSIS.md
/// "Models") with
/// x = x(test) − x(reference), where a 2.5d stimulus's x is its s and the
/// others' are the x_MODE keys (default 0); alpha from `alpha` or from the
/// tan-power law at the trial's θ via AlphaForThreshold.
class PsychometricObserver : public SimulatedObserver {
 public:
  PsychometricObserver(const ObserverModel& model, double design_guess_rate,
                       int observer_index);
  SimulatedDecision Decide(const Trial& trial) override;
  /// P(chose test) on `trial`.
  double Probability(const Trial& trial) const;

 private:
  double X(const StimulusSpec& spec) const;
  ObserverModel model_;
  double guess_;
  int observer_index_;
};

/// The image-computable observer: measures both stimuli's contrast, adds
/// independent normal noise of SD `noise` to each and chooses the larger;
/// with probability `lapse`, or when a contrast is undefined, it guesses.
class ContrastObserver : public SimulatedObserver {
 public:
  ContrastObserver(const ObserverModel& model, int observer_index,
                   StimulusMeasure* measure);
  SimulatedDecision Decide(const Trial& trial) override;

 private:
  ObserverModel model_;
  int observer_index_;
  StimulusMeasure* measure_;  // not owned
};

struct ObserverMake {
  std::unique_ptr<SimulatedObserver> observer;
  std::string error;  // when observer is null: one line naming the key
};

/// Builds the observer of `model` for `protocol` and observer index (>= 1).
/// Checks what needs the protocol: the tan-power law needs every θ in
/// (0°, 90°); a contrast observer needs `measure` (not owned; must outlive
/// the observer).
ObserverMake MakeObserver(const ObserverModel& model, const Protocol& protocol,
                          int observer_index, StimulusMeasure* measure);

/// How long a wait of `frames` frames lasts for a simulated observer: the
/// frames themselves, or one frame with realtime=false (a wait of 0 frames
/// stays 0). `relief simulate`'s nominal clock and `relief run --simulate`
/// both use it.
int SimulatedWaitFrames(const ObserverModel& model, int frames);

/// When a simulated observer answers a trial with `timing`, in seconds from
/// the last interval's onset.
struct SimulatedResponseTiming {
  /// The model's rt, or one frame (1 / timing.refresh_hz) with
  /// realtime=false.
  double response_time_s = 0;
  /// The trial's response timeout (SimulatedWaitFrames of its frames, in
  /// seconds); 0: none.
  double timeout_s = 0;
  /// The timeout comes first: no response is logged.
  bool times_out = false;
};
SimulatedResponseTiming SimulatedResponse(const ObserverModel& model,
                                          const TrialTiming& timing);

/// A uniform in [0, 1) that depends only on its arguments.
double CounterUniform(uint64_t seed, int observer_index, int trial_number,
                      uint64_t stream);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_OBSERVERS_H_
