// One trial as the session engine hands it to a runner (the full-screen GL
// runner or the headless simulator): what to show, where, for how long, and
// which keys answer it.
#ifndef RELIEF_PROTOCOLS_TRIAL_H_
#define RELIEF_PROTOCOLS_TRIAL_H_

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "relief/protocols/protocol.h"
#include "relief/protocols/stimulus_spec.h"

namespace relief::protocols {

/// Durations of one trial in frames of the session's refresh rate.
struct TrialTiming {
  double refresh_hz = 60;           // the rate the frames were computed for
  int fixation_frames = 0;          // fixation mark before the first interval
  int stimulus_frames = 0;          // each interval; 0: until the response
  int isi_frames = 0;               // blank between intervals (sequential only)
  int iti_frames = 0;               // blank after the response
  int response_timeout_frames = 0;  // after the last onset; 0: none
};

struct Trial {
  int number = 0;  // 1-based over every logged trial (practice included)
  int slot = 0;    // 1-based position in the session's trial list
  int block = 0;   // 0 for practice trials, then 1, 2, ...
  bool practice = false;
  DesignType design = DesignType::kConstant;
  int condition = 0;      // 1-based index into Conditions(protocol)
  std::string staircase;  // staircase id ("sc01", ...); "" when none
  /// The trial's s: the test's (constant, staircase) or the 2.5d item's
  /// (paired); nullopt when no interval is rendered in 2.5d.
  std::optional<double> s;
  /// The reference's s when the reference is rendered in 2.5d.
  std::optional<double> reference_s;
  StimulusSpec test;       // paired designs: the first-listed mode
  StimulusSpec reference;  // paired designs: the second-listed mode
  Layout layout = Layout::kSideBySide;
  /// Where the test is: 0 = left (side by side) or first (sequential),
  /// 1 = right or second.
  int test_interval = 0;
  TrialTiming timing;
  /// keys[i] chooses interval i (0 = left/first, 1 = right/second).
  std::array<std::string, 2> keys;

  /// The stimulus of interval i (0 = left/first, 1 = right/second).
  const StimulusSpec& Interval(int i) const {
    return i == test_interval ? test : reference;
  }
  /// "left", "right", "first" or "second": where the test is.
  std::string_view TestSide() const {
    if (layout == Layout::kSequential) {
      return test_interval == 0 ? "first" : "second";
    }
    return test_interval == 0 ? "left" : "right";
  }
};

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_TRIAL_H_
