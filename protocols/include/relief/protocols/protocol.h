// A Relief experiment protocol: the TOML schema documented in
// protocols/README.md, parsed and validated into plain data.
//
// LoadProtocol() reads a file; ParseProtocol() reads text. Both check every
// key (unknown keys, wrong types, out-of-range values, inconsistent
// combinations, missing textures and meshes, TOML syntax) and return every
// problem found as a Diagnostic that names the file, line and key. A
// protocol comes back only when there is none.
#ifndef RELIEF_PROTOCOLS_PROTOCOL_H_
#define RELIEF_PROTOCOLS_PROTOCOL_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/protocols/stimulus_spec.h"

namespace relief::protocols {

/// The schema version this parser reads (`schema = 1`).
inline constexpr int kSchemaVersion = 1;

/// One problem in a protocol file.
struct Diagnostic {
  std::string file;  // as given to the loader
  int line = 0;      // 1-based; 0 when the problem has no line (unreadable)
  std::string key;   // dotted key path, e.g. "design.repetitions",
                     // "factors.s[2]"; "toml" for syntax errors
  std::string message;
  /// "FILE:LINE: key: message" (or "FILE: key: message" without a line).
  std::string ToString() const;
};

enum class DesignType { kConstant, kPaired, kStaircase };
std::string_view DesignName(DesignType type);  // "constant", ...

enum class Layout { kSideBySide, kSequential };
std::string_view LayoutName(Layout layout);  // "side_by_side", "sequential"

/// A duration given in milliseconds or in frames.
struct Duration {
  enum class Unit { kMilliseconds, kFrames };
  Unit unit = Unit::kMilliseconds;
  double value = 0;  // ms (>= 0) or a whole number of frames (>= 0)
  /// Frames at `refresh_hz` (> 0): the value itself for kFrames, else
  /// round(ms · hz / 1000), and at least 1 when ms > 0.
  int Frames(double refresh_hz) const;
};

struct ExperimentSettings {
  std::string task;  // BIDS task label, [A-Za-z0-9]+
  std::string description;
  uint64_t seed = 0;
  std::string question = "Which one looks rougher?";
};

struct FactorLevels {
  std::vector<double> s;          // empty when no interval takes s from here
  std::vector<double> theta_deg;  // degrees, [0, 90]
  std::vector<double> phi_deg;    // degrees, [-360, 360]
  std::vector<std::string> object;
  std::vector<std::string> texture;
};

enum class StepType { kLinear, kLog, kDecibel };
std::string_view StepTypeName(StepType type);  // "linear", "log", "db"

enum class StaircaseMethod { kUpDown, kQuest };
std::string_view StaircaseMethodName(StaircaseMethod m);  // "updown", "quest"

enum class QuestPlacement { kMean, kMode };

struct StaircaseSettings {
  StaircaseMethod method = StaircaseMethod::kUpDown;
  std::vector<double> start;  // one staircase per start value per condition
  double min = 0;             // the level's range, within [0, 1]
  double max = 1;
  int max_trials = 0;  // trials per staircase at most (>= 1)
  int min_trials = 0;  // trials before a reversal or precision stop
  // updown
  int up = 1;    // consecutive "reference chosen" responses → level up
  int down = 3;  // consecutive "test chosen" responses → level down
  std::vector<double> step_sizes;  // step after i reversals: step_sizes[i]
  StepType step_type = StepType::kLinear;
  int max_reversals = 0;  // stop after this many reversals (0: no rule)
  // quest
  std::string quest_family = "weibull";  // analysis::Family name
  double quest_beta = 3.5;
  double quest_lapse = 0.01;
  double prior_sd = 0.2;  // prior SD of the threshold, in s units
  int grid_points = 401;
  QuestPlacement placement = QuestPlacement::kMean;
  double stop_sd = 0;  // stop when the posterior SD is below this (0: never)
};

struct StimulusSettings {
  SizeSource size_source = SizeSource::kPixels;
  int width_px = 512, height_px = 512;   // derived when given in degrees
  double width_deg = 0, height_deg = 0;  // when size_source == kDegrees
  int gap_px = 64;                       // edge-to-edge, side by side
  double gap_deg = 0;                    // when the gap was given in degrees
  double texture_scale = 1;
  stimuli::Fiducial fiducial;
  stimuli::Profile profile = stimuli::Profile::kPaper;
  double roughness = 0.3;
  int offset_range = 1024;  // offsets uniform in [0, offset_range) texels
};

struct TimingSettings {
  Duration fixation{Duration::Unit::kMilliseconds, 500};
  std::optional<Duration> stimulus;  // nullopt: until the response
  Duration isi{Duration::Unit::kMilliseconds, 500};  // sequential only
  Duration iti{Duration::Unit::kMilliseconds, 500};
  std::optional<Duration> response_timeout;  // nullopt: wait for ever
};

struct ResponseSettings {
  // keys[0] chooses the left (or first) stimulus, keys[1] the right (or
  // second). Names as listed in protocols/README.md ("left", "f", "1", ...).
  std::vector<std::string> keys = {"left", "right"};
  std::string pause_key = "escape";
};

struct InstructionSettings {
  std::string text;
  std::string break_text = "Take a short break. Press space to continue.";
  std::string practice_end_text =
      "End of the practice trials. Press space to start the experiment.";
  std::string end_text = "Thank you! The session is complete.";
};

struct PracticeSettings {
  int trials = 0;
  std::vector<double> s;  // s levels used by practice trials
};

struct DisplaySettings {
  double background = 0.5;  // gray level in [0, 1]
  std::optional<double> gamma = 2.2;
  // Luminance calibration: (digital value 0..255, cd/m²), strictly
  // increasing in both, first value 0, last 255. Exclusive with gamma.
  std::vector<std::pair<int, double>> calibration;
  std::optional<double> viewing_distance_cm;
  std::optional<double> screen_width_cm;
  std::optional<int> screen_width_px;
  std::optional<int> screen_height_px;
  double refresh_hz = 60;  // nominal; the runner measures the real one
  int dither_bits = 0;     // 0: off; 9..16: spatial dithering to this depth
  int screen = 0;          // monitor index
};

/// A validated protocol.
struct Protocol {
  std::string file;       // the path it was loaded from, as given
  std::string directory;  // absolute folder, the base of relative paths
  std::string text;       // the file's exact bytes
  std::string sha256;     // SHA-256 of `text`, hex

  int schema = kSchemaVersion;
  ExperimentSettings experiment;
  DesignType design = DesignType::kConstant;
  int repetitions = 1;  // per condition (constant, paired), over all blocks
  int blocks = 1;
  double guess_rate = 0.5;  // of the design's 2AFC decision
  FactorLevels factors;
  stimuli::Mode test_mode = stimuli::Mode::k25D;
  stimuli::Mode reference_mode = stimuli::Mode::kDiffuse;
  double reference_s = 0;
  std::string reference_preset = "low";  // physical references
  uint64_t reference_surface_seed = 1;
  std::vector<stimuli::Mode> paired_modes;
  StaircaseSettings staircase;
  StimulusSettings stimulus;
  Layout layout = Layout::kSideBySide;
  TimingSettings timing;
  ResponseSettings response;
  InstructionSettings instructions;
  PracticeSettings practice;
  int break_every = 0;  // extra break every N trials within a block (0: none)
  DisplaySettings display;
};

/// What the loader does with texture and mesh references. Mesh files are
/// always read (stimuli::LoadObjMesh, within its limits) when assets are
/// required; texture files are only checked to be readable regular files
/// unless `check_asset` decodes them.
struct LoadOptions {
  /// Called for every texture file (after the file was found readable) and
  /// every mesh (after it loaded); returns "" when the asset is usable, or
  /// what is wrong with it. Lets the app plug in the renderer's loaders.
  /// May be empty.
  std::function<std::string(const std::string& absolute_path, bool is_mesh)>
      check_asset;
  /// Whether missing or unreadable texture and mesh files are errors.
  bool require_assets = true;
  bool IsValid(std::string* why) const;
};

struct LoadResult {
  std::optional<Protocol> protocol;     // set only when diagnostics is empty
  std::vector<Diagnostic> diagnostics;  // in file order
  bool ok() const { return protocol.has_value(); }
};

/// The largest protocol file LoadProtocol reads: 1 MiB, a hundred times the
/// largest example; parsing takes at most about 50 bytes of memory per byte
/// of text. (Larger files, FIFOs, devices and folders are refused before
/// anything is read.)
inline constexpr int64_t kMaxProtocolBytes = int64_t{1} << 20;

/// Reads and validates the protocol at `path`. Never throws for bad input.
/// At most the first 1000 problems are listed, then how many more there
/// are.
LoadResult LoadProtocol(const std::string& path,
                        const LoadOptions& options = {});

/// Validates protocol `text` as if read from `path` (used for the messages
/// and as the base of relative paths; the file itself is not read).
LoadResult ParseProtocol(std::string_view text, const std::string& path,
                         const LoadOptions& options = {});

/// Built-in objects ("plane", "cylinder", "sphere", "torus").
const std::vector<std::string>& BuiltinObjects();

/// Response key names accepted by the schema.
const std::vector<std::string>& KeyNames();

/// Pixels spanned by `degrees` of visual angle centred on the line of
/// sight: 2·d·tan(deg/2) / (screen_width_cm / screen_width_px), rounded.
/// Requires viewing distance and screen size.
int PixelsForDegrees(double degrees, double viewing_distance_cm,
                     double screen_width_cm, int screen_width_px);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_PROTOCOL_H_
