// The display-free arithmetic of the experiment runner (`relief run`): how
// a rendered gray value becomes a digital value on the screen (gamma, a
// luminance calibration table, spatial dithering), how frame timing is read
// from buffer swaps (the refresh rate, dropped frames), and which GLFW key a
// protocol key name is. The runner's shader evaluates DisplayTransfer's
// formulas on the GPU (app/runner.cc); these functions are the reference
// the tests check, and the runner's lookup table comes from them.
#ifndef RELIEF_APP_PRESENTATION_H_
#define RELIEF_APP_PRESENTATION_H_

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "relief/protocols/protocol.h"

namespace relief::app {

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

/// The GLFW key code of a protocol key name (protocols::KeyNames()), or
/// nullopt.
std::optional<int> GlfwKeyForName(std::string_view name);

/// The observer index that seeds a simulated observer's responses: N for
/// labels "simN" (sim01 is 1, as `relief simulate` numbers them), else 1.
int SimulatedObserverIndex(std::string_view observer);

}  // namespace relief::app

#endif  // RELIEF_APP_PRESENTATION_H_
