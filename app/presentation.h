// The display-free arithmetic of the experiment runner (`relief run`): how
// a rendered gray value becomes a digital value on the screen (gamma, a
// luminance calibration table, spatial dithering), how frame timing is read
// from buffer swaps (the refresh rate, dropped frames), and which GLFW key a
// protocol key name is. DisplayTransfer's formulas are written once
// (stimuli/include/relief/stimuli/display_transfer.inc): this class evaluates
// them in double, the runner's shader (app/display_program.h) in float, and a
// test sweeps every 8-bit level through both.
#ifndef RELIEF_APP_PRESENTATION_H_
#define RELIEF_APP_PRESENTATION_H_

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "relief/protocols/frame_record.h"
#include "relief/protocols/protocol.h"
#include "relief/stimuli/display_formula.h"

namespace relief::app {

namespace display_formula = stimuli::display_formula;

/// Maps a rendered gray value, read as linear luminance relative to the
/// display's range (0 = the lowest, 1 = the highest luminance it shows),
/// to the digital drive value in [0, 1] that shows that luminance.
class DisplayTransfer {
 public:
  enum class Kind {
    kIdentity,     // no gamma and no table: values are shown as they are
    kGamma,        // drive = linear^(1/gamma)
    kCalibration,  // drive = the table's inverse at the wanted luminance
  };

  /// The identity, no dithering.
  DisplayTransfer() { Sync(); }

  /// From a protocol's [display]: a calibration table when given, else the
  /// gamma (the protocol's default is 2.2), else the identity. Dithering
  /// from dither_bits (0: off).
  static DisplayTransfer FromDisplay(const protocols::DisplaySettings& display);
  static DisplayTransfer Identity();
  /// `gamma` in [0.5, 5] (the protocol's range; others are clamped).
  static DisplayTransfer Gamma(double gamma);
  /// `table`: (digital value 0..255, cd/m²) pairs, as the protocol checks
  /// them (at least 2, both strictly increasing, first value 0, last 255).
  /// A table that breaks these rules gives the identity.
  static DisplayTransfer Calibration(std::vector<std::pair<int, double>> table);

  /// With `bits` in 9..16, Quantize dithers to that many bits; 0: off.
  DisplayTransfer& WithDither(int bits);

  Kind kind() const { return kind_; }
  double gamma() const { return gamma_; }
  int dither_bits() const { return dither_bits_; }
  /// kCalibration: the table's (digital value, cd/m²) points; else empty.
  const std::vector<std::pair<int, double>>& table() const { return table_; }
  /// The parameters of the shared source
  /// (stimuli/include/relief/stimuli/display_transfer.inc).
  const display_formula::Formula& formula() const { return formula_; }

  /// The drive value in [0, 1] for `linear` (clamped to [0, 1]; NaN gives
  /// 0). Continuous: not yet quantised to 8 bits.
  double Map(double linear) const;

  /// For a calibration table: the luminance (cd/m²) that drive value
  /// `drive` in [0, 1] shows, interpolated linearly between the table's
  /// points. Other kinds: the relative luminance drive^gamma (or drive).
  double Luminance(double drive) const;

  /// The 8-bit value shown at pixel (x, y) for `drive` (Map's result).
  /// Without dithering, round(drive * 255). With dithering, the drive is
  /// first rounded to dither_bits bits, then to 8 bits up or down by an
  /// ordered (4 x 4 Bayer) threshold at (x mod 4, y mod 4), so that the
  /// mean over a 4 x 4 block equals the dithered value to within 1/16 of
  /// an 8-bit step.
  int Quantize(double drive, int x, int y) const;

  /// Map sampled at n >= 2 equally spaced linear values 0, 1/(n-1), ..., 1:
  /// the lookup table the runner's shader interpolates for calibration
  /// tables.
  std::vector<float> Table(int n) const;

  /// "gamma 2.2", "calibration table (5 points, 0.5-120 cd/m2)",
  /// "identity", plus ", dithering to 10 bits"; for the log.
  std::string Description() const;

 private:
  Kind kind_ = Kind::kIdentity;
  double gamma_ = 1;
  std::vector<std::pair<int, double>> table_;
  int dither_bits_ = 0;
  display_formula::Formula formula_{};  // kind_, gamma_, table_, dither_bits_
  void Sync();                          // formula_ from the members
};

/// The 4 x 4 Bayer threshold in (0, 1) at pixel (x, y): (rank + 0.5) / 16.
double BayerThreshold(int x, int y);

/// Frames missed by one buffer swap that came `interval_s` after the
/// previous one at a refresh period of `period_s`: 0 while the interval is
/// at most 1.5 periods, else round(interval / period) - 1 (the excess
/// frames). Non-finite or non-positive inputs: 0.
int DroppedFrames(double interval_s, double period_s);

/// The refresh period estimated from the times of consecutive buffer swaps
/// (seconds, increasing): the median of their differences. nullopt with
/// fewer than 2 times or no positive finite difference.
std::optional<double> MedianSwapInterval(const std::vector<double>& times);

/// Whether a measured refresh rate (Hz) looks like a real vsync'd display:
/// within [20, 500] Hz. Off-screen servers (Xvfb) and drivers that ignore
/// the swap interval return at once, giving absurd rates.
bool PlausibleRefreshHz(double hz);

/// The start-up sync test's rules (docs/GL.md, "The sync test"). The
/// defaults sample at most 0.4 s (and two warm-up swaps before), well under a
/// second at any refresh rate a psychophysics display runs at.
struct SyncThresholds {
  int warmup_swaps = 2;      // swapped first, not timed
  int max_intervals = 24;    // swap intervals sampled at most
  double max_seconds = 0.4;  // and for at most this long
  /// After this many intervals, a median below min_blocking of the nominal
  /// period ends the test at once: swaps do not block.
  int early_intervals = 5;
  double min_blocking = 0.5;
  int max_missed = 2;          // intervals over 1.5 nominal periods
  int min_valid = 20;          // intervals without a missed refresh
  double max_deviation = 0.1;  // |mean - nominal| / nominal period
  double max_sd_s = 0.001;     // standard deviation (n - 1) of the intervals
};

/// What the sync test measured and its verdict.
struct SyncReport {
  double nominal_hz = 0;
  int intervals = 0;   // sampled
  double seconds = 0;  // from the first timed swap to the last
  std::optional<double> median_interval_s;  // all intervals
  bool blocks = false;  // the median is at least min_blocking periods
  int missed = 0;       // intervals over 1.5 nominal periods
  int valid = 0;        // the others
  std::optional<double> mean_interval_s;  // over the valid intervals
  std::optional<double> sd_s;             // over the valid intervals
  std::optional<double> measured_hz;      // 1 / mean_interval_s
  bool passed = false;
  /// When not passed: the first figure that failed, one line ("swaps do
  /// not block: ...").
  std::string failure;
  SyncThresholds thresholds;

  /// The report for a person, one figure a line, with the thresholds.
  std::string Describe() const;
  /// The figures as a JSON object (text), for the session file.
  std::string Json() const;
};

/// Whether the sync test has sampled enough: `times` are the timed swaps
/// so far (seconds, increasing). True after max_intervals intervals or
/// max_seconds, and as soon as the verdict is known: more than max_missed
/// missed swaps, or (after early_intervals) swaps that do not block.
bool SyncSamplingDone(const std::vector<double>& times, double nominal_hz,
                      const SyncThresholds& thresholds);

/// The verdict on swap times `times` (seconds, increasing) at the display's
/// nominal rate `nominal_hz` (> 0). The figures are checked in this order
/// and the first that fails is the failure: swaps block; missed swaps at
/// most max_missed; at least min_valid valid intervals; their mean within
/// max_deviation of the nominal period; their SD at most max_sd_s.
SyncReport AnalyseSwaps(const std::vector<double>& times, double nominal_hz,
                        const SyncThresholds& thresholds = {});

/// Runs the sync test: `show_frame` draws one frame, swaps the buffers and
/// returns the time after the swap (seconds, a monotonic clock); it is
/// called warmup_swaps times untimed, then until SyncSamplingDone, and the
/// timed swaps are analysed (AnalyseSwaps). `times` (optional) receives
/// them.
SyncReport RunSyncTest(const std::function<double()>& show_frame,
                       double nominal_hz, const SyncThresholds& thresholds = {},
                       std::vector<double>* times = nullptr);

/// The gray level (0..255) of the photodiode marker for a frame showing
/// `content` of trial `trial` (0: none): 16 k + trial mod 16, with k from 0
/// to 8 for the frames without stimuli (sync_test, instructions, break,
/// pause, end, fixation, isi, blank, iti: at most 143), and 160, 192 and
/// 224 + trial mod 16 for side_by_side, interval1 and interval2, so that a
/// photodiode thresholded near 150 sees exactly the stimulus frames.
int MarkerLevel(protocols::FrameContent content, int trial);
/// The content and trial mod 16 that `level` encodes; nullopt for a level
/// no frame is drawn with.
std::optional<std::pair<protocols::FrameContent, int>> DecodeMarker(int level);

/// The GLFW key code of a protocol key name (protocols::KeyNames()), or
/// nullopt.
std::optional<int> GlfwKeyForName(std::string_view name);

/// The observer index that seeds a simulated observer's responses: N for
/// labels "simN" (sim01 is 1, as `relief simulate` numbers them), else 1.
int SimulatedObserverIndex(std::string_view observer);

}  // namespace relief::app

#endif  // RELIEF_APP_PRESENTATION_H_
