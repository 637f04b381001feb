// The conditions of a protocol and the trial list of a session: generated
// up front from a seed, saved with the session, byte-for-byte reproducible.
//
// Placement (left/right or first/second) is counterbalanced per condition
// (per staircase): half of its trials put the test on each side, an odd one
// out decided by the seed. Order is random within each block. Staircase
// trials are slots: which staircase runs on each trial is fixed here, the
// level is decided at run time from the responses so far, and the slots of a
// staircase that has ended are skipped.
#ifndef RELIEF_PROTOCOLS_TRIAL_LIST_H_
#define RELIEF_PROTOCOLS_TRIAL_LIST_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/protocols/protocol.h"

namespace relief::protocols {

/// One cell of the factorial design. Conditions are numbered from 1 in the
/// order (outermost first) paired item pair, object, texture, theta_deg,
/// phi_deg, s, each in the order the protocol lists its levels.
struct Condition {
  int index = 0;
  std::string object;
  std::string texture;
  double theta_deg = 0;
  double phi_deg = 0;
  std::optional<double> s;  // nullopt: staircase-controlled or no 2.5d
  stimuli::Mode test_mode = stimuli::Mode::k25D;
  stimuli::Mode reference_mode = stimuli::Mode::kDiffuse;
};

/// All conditions of a valid protocol.
std::vector<Condition> Conditions(const Protocol& protocol);

/// One staircase of a staircase design: one per condition and start level,
/// ids "sc01", "sc02", ... in condition order, then start order.
struct Track {
  std::string id;
  int condition = 0;  // 1-based
  double start = 0;
};

/// The staircases of a staircase design (empty for other designs).
std::vector<Track> Tracks(const Protocol& protocol);

/// A texture offset in texels.
struct Offset {
  int x = 0;
  int y = 0;
  bool operator==(const Offset&) const = default;
};

/// One slot of the trial list.
struct PlannedTrial {
  int slot = 0;   // 1-based
  int block = 0;  // 0: practice
  bool practice = false;
  int condition = 0;        // 1-based
  int track = -1;           // 0-based staircase index; -1: none
  std::optional<double> s;  // fixed s; nullopt: the staircase decides
  int test_interval = 0;    // 0: left/first, 1: right/second
  Offset test_offset;
  Offset reference_offset;  // always different from test_offset
  bool operator==(const PlannedTrial&) const = default;
};

struct TrialList {
  uint64_t seed = 0;
  std::vector<PlannedTrial> trials;
};

/// The seed of a session's trial list: the protocol's seed mixed with the
/// observer label and session number, so that each observer and session gets
/// its own (reproducible) order.
uint64_t SessionSeed(uint64_t protocol_seed, std::string_view observer,
                     int session);

/// Generates the trial list of a valid protocol from `seed`: practice trials
/// first (block 0), then blocks 1..design.blocks.
TrialList GenerateTrialList(const Protocol& protocol, uint64_t seed);

/// The list as a TSV table (header + one row per slot), as saved in the
/// session's `_trials.tsv`.
std::string FormatTrialList(const TrialList& list, const Protocol& protocol);

struct TrialListParse {
  std::optional<TrialList> list;
  std::string error;  // "line N: what is wrong" when list is empty
};

/// Reads back FormatTrialList()'s text for `protocol`, checking every row
/// against the protocol's conditions and staircases.
TrialListParse ParseTrialList(std::string_view text, const Protocol& protocol,
                              uint64_t seed);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_TRIAL_LIST_H_
