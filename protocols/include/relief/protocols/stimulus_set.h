// Which stimuli a protocol can show: the StimulusSpec of every trial
// interval, built in one place (the session engine uses the same builder),
// and the distinct stimuli of a protocol for `relief stimuli`.
//
// A protocol's trial intervals differ in their texture offsets, which are
// drawn per session from SessionSeed(seed, observer, session), and, in
// staircase designs, in s, which is decided at run time. So "the stimuli of
// a protocol" needs a policy; StimulusSetOptions chooses it:
//
//   - conditions (default): every condition's test and reference at texture
//     offset (0, 0), practice levels included;
//   - session: the exact intervals of one observer's session (its saved
//     trial list would be generated from the same seed).
//
// In both, a staircase-controlled test is generated at its candidate levels:
// the levels known before any response (StaircaseCandidateLevels).
#ifndef RELIEF_PROTOCOLS_STIMULUS_SET_H_
#define RELIEF_PROTOCOLS_STIMULUS_SET_H_

#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "relief/base/status.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/stimulus_spec.h"
#include "relief/protocols/trial_list.h"

namespace relief::protocols {

/// The stimulus of one interval: `mode` at level `s` (used only when mode
/// is 2.5d) for condition `condition`, at texture offset `offset`. Texture
/// and mesh paths are resolved against the protocol's folder.
StimulusSpec MakeStimulusSpec(const Protocol& protocol,
                              const Condition& condition, stimuli::Mode mode,
                              double s, const Offset& offset);

/// The s of a trial's two intervals, from the trial's level `s` (the
/// condition's, practice's or staircase's; nullopt when none): `test_s`
/// applies to the test (when it is 2.5d), `reference_s` to the reference
/// (reference.s in constant and staircase designs, the trial's s for the
/// 2.5d item of a paired design).
struct IntervalLevels {
  std::optional<double> test_s;       // the trial's s column
  std::optional<double> reference_s;  // the trial's reference_s column
};
IntervalLevels LevelsOfTrial(const Protocol& protocol,
                             const Condition& condition,
                             std::optional<double> s);

/// The levels at which a staircase-controlled test can be shown before any
/// response is known, ascending and distinct: every staircase's first level
/// (a fresh procedure's Next(): the start of an up/down staircase, the prior
/// mean of QUEST placed at its mean), and, for QUEST
/// placed at the posterior mode, every grid point (the only levels it can
/// choose). Later up/down and QUEST-mean levels depend on the responses (and
/// on floating-point accumulation of steps), so they are not on a finite
/// grid; `extra` adds levels (clamped to [staircase.min, staircase.max]).
/// Empty for designs without staircases.
std::vector<double> StaircaseCandidateLevels(const Protocol& protocol,
                                             const std::vector<double>& extra);

struct StimulusSetOptions {
  /// Empty: each condition at offset (0, 0). Otherwise a BIDS label: the
  /// stimuli of that observer's session `session`.
  std::string observer;
  int session = 1;
  /// Extra levels of staircase-controlled tests, each in [0, 1].
  std::vector<double> staircase_levels;
  bool IsValid(std::string* why) const;
};

/// One distinct stimulus and where the protocol uses it.
struct StimulusItem {
  StimulusSpec spec;
  std::string hash;             // spec.ContentHash()
  std::vector<int> conditions;  // 1-based condition (or grid cell) indices
  /// "test", "reference", "practice_test", "practice_reference" (in that
  /// order): the intervals that show it.
  std::vector<std::string> roles;
  std::vector<int> slots;  // trial-list slots showing it (session policy)
};

/// Collects distinct stimuli in first-use order: a spec whose content hash
/// was seen before only adds its uses to that item, so that conditions that
/// produce the same image share it.
class StimulusCollector {
 public:
  /// Adds a use of `spec`: `condition` (> 0, or 0 for none), `role` ("" for
  /// none) and trial-list `slot` (> 0, or 0 for none).
  void Add(const StimulusSpec& spec, int condition, const std::string& role,
           int slot);
  size_t size() const { return items_.size(); }
  /// The items collected so far; the collector is left empty.
  std::vector<StimulusItem> Take();

 private:
  std::vector<StimulusItem> items_;
  std::unordered_map<std::string, size_t> index_;
};

/// The distinct stimuli of a valid protocol under `options`, in a stable
/// order, the first use of a stimulus placing it. Conditions policy: for
/// each condition in order, its test (at each candidate level, ascending,
/// for staircases) and its reference, all at offset (0, 0); then, when the
/// protocol has practice trials, each condition's practice test and
/// reference at each practice level. Session policy: the trial list's slots
/// in order, each slot's test (at each candidate level for staircase slots)
/// then its reference, at the slot's offsets. kInvalidInput with a one-line
/// message (StimulusSetOptions::IsValid's) for invalid options.
Result<std::vector<StimulusItem>> ProtocolStimuli(
    const Protocol& protocol, const StimulusSetOptions& options);

/// A part of a stimulus set: shard `index` of `count` (1-based).
struct Shard {
  int index = 1;
  int count = 1;
  bool IsValid(std::string* why) const;
  bool whole() const { return count == 1; }
  /// Whether the stimulus with content hash `hash` (16 hex digits) belongs
  /// to this shard: (its value as a number) mod count == index - 1. Stable
  /// when other stimuli are added or removed.
  bool Contains(const std::string& hash) const;
};

/// Parses "I/N" (1 <= I <= N <= 100000); kInvalidInput naming `text`
/// otherwise.
Result<Shard> ParseShard(const std::string& text);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_STIMULUS_SET_H_
