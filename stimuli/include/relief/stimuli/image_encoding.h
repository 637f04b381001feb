// How the values of an image file relate to luminance, for presenters other
// than relief run (`relief stimuli --encode`, docs/INTEROP.md "The images'
// encoding").
//
// The renderer's values t are linear luminance relative to the display's
// range (0 its lowest, 1 its highest). relief run shows them through the
// display transfer (display_transfer.inc). An encoding writes instead the
// values v that the display must be sent for t, and tags the PNG so that a
// colour-managed reader decodes v back to t:
//
//   none          v = t, no tag (the files Relief has always written)
//   linear        v = t, gAMA 1.0
//   gamma:G       v = t^(1/G) (the display transfer's gamma), gAMA 1/G
//   srgb          v = the sRGB encoding of t (IEC 61966-2-1), sRGB chunk
//                 (perceptual intent) with gAMA 0.45455 and the sRGB cHRM
//   calibration   v = the calibration table's inverse at lo + t (hi - lo)
//                 (the display transfer's), iCCP: an ICC v2 display profile
//                 whose tone curve is the table's forward transfer at the
//                 256 digital values, normalised to its white (hi)
//
// Statistics are never computed from encoded values: encode only when
// writing a file.
#ifndef RELIEF_STIMULI_IMAGE_ENCODING_H_
#define RELIEF_STIMULI_IMAGE_ENCODING_H_

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "relief/base/status.h"
#include "relief/stimuli/display_formula.h"

namespace relief::stimuli {

/// A luminance calibration table: (digital value 0..255, cd/m²) pairs, as
/// a protocol's [display] calibration takes them.
using CalibrationTable = std::vector<std::pair<int, double>>;

/// Ok when `table` is one that the display transfer takes (the protocol's
/// rules): 2 to 256 pairs, digital values whole numbers 0..255 beginning
/// with 0 and ending with 255, luminances finite in [0, 100000] cd/m², both
/// strictly increasing. Otherwise kInvalidInput saying which rule fails,
/// naming the pair by its 1-based position.
Status CheckCalibrationTable(const CalibrationTable& table);

/// Reads a calibration table from a text file: one `value cd_m2` pair per
/// line, separated by a tab, spaces or a comma (TSV or CSV); blank lines and
/// lines beginning with '#' are skipped, and so is a first line that does
/// not begin with a number (a header such as `value<TAB>cd_m2`).
/// kInvalidInput with one line naming the file (and the line) for a missing
/// or unreadable file, a line that is not two numbers, or a table that
/// CheckCalibrationTable refuses.
Result<CalibrationTable> ReadCalibrationTable(const std::string& path);

class ImageEncoding {
 public:
  enum class Kind { kNone, kLinear, kGamma, kSrgb, kCalibration };

  /// kNone: linear values, untagged.
  ImageEncoding() = default;
  static ImageEncoding Linear();
  /// `gamma` in [0.5, 5] (RELIEF_CHECKed).
  static ImageEncoding Gamma(double gamma);
  static ImageEncoding Srgb();
  /// `table` valid for CheckCalibrationTable (RELIEF_CHECKed); `source` is
  /// the file it came from, for Name().
  static ImageEncoding Calibration(CalibrationTable table, std::string source);

  /// Parses a `--encode` value: linear, gamma:G (G in [0.5, 5]), srgb or
  /// calibration:FILE (ReadCalibrationTable). kInvalidInput with one line
  /// naming the value (or the file and line) otherwise.
  static Result<ImageEncoding> Parse(std::string_view spec);

  Kind kind() const { return kind_; }
  bool is_none() const { return kind_ == Kind::kNone; }
  double gamma() const { return gamma_; }
  const CalibrationTable& table() const { return table_; }

  /// The value to store, in [0, 1], for relative linear luminance `t`
  /// (clamped to [0, 1]; NaN gives 0). Not quantised.
  double Encode(double t) const;
  /// The relative luminance that stored value `v` in [0, 1] stands for, as
  /// its tag declares it: Encode's inverse. For a calibration, the
  /// luminance relative to the display's white, L(v) / hi, as the ICC tone
  /// curve holds it (not relative to the range: that is (L - lo) / (hi -
  /// lo)).
  double Decode(double v) const;

  /// "none", "linear", "gamma:2.2", "srgb", "calibration:FILE".
  std::string Name() const;
  /// What changes the files: Name() with, for a calibration, its table
  /// instead of the file's name ("calibration:0=0.5,128=20.1,255=120").
  std::string Key() const;
  /// The calibration table as text, "0=0.5,128=20.1,255=120" (empty for the
  /// other kinds).
  std::string TableText() const;
  /// One sentence for people: what the values are and how they are tagged.
  std::string Description() const;

  /// The PNG chunks (length, type, data and CRC each, in the order they go
  /// between IHDR and IDAT) that declare this encoding for an image of
  /// `channels` channels (1, 2: gray; 3, 4: RGB): empty for kNone; gAMA;
  /// sRGB, gAMA and cHRM; or iCCP (a gray profile, or for RGB a
  /// matrix/TRC profile with the sRGB primaries and the same curve on every
  /// channel).
  std::string PngChunks(int channels) const;

  /// The ICC v2 display profile of a calibration (uncompressed): header,
  /// desc, wtpt, kTRC (a 256-entry curv table; or rXYZ, gXYZ, bXYZ, rTRC,
  /// gTRC and bTRC for `rgb`) and cprt. Empty for the other kinds.
  std::string IccProfile(bool rgb) const;

 private:
  Kind kind_ = Kind::kNone;
  double gamma_ = 1;
  CalibrationTable table_;
  std::string source_;
  display_formula::Formula formula_{};  // the display transfer's parameters
};

/// The sRGB transfer (IEC 61966-2-1): linear `t` in [0, 1] to the encoded
/// value, and back. Clamped to [0, 1]; NaN gives 0.
double SrgbEncode(double t);
double SrgbDecode(double v);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_IMAGE_ENCODING_H_
