// The four shading models (docs/STIMULI.md "The four modes") and the
// quantities behind them.
//
// Angles are in radians unless a name says _deg. Gray values are in [0, 1].
// The functions here are the exact reference, in double precision; the
// renderer evaluates the same models through per-texel tables
// (relief/stimuli/tables.h) and the shared formulas of shading_formula.inc, and
// the tests prove the two equal.
#ifndef RELIEF_STIMULI_SHADING_H_
#define RELIEF_STIMULI_SHADING_H_

#include <optional>
#include <string>
#include <string_view>

namespace relief::stimuli {

class Texture;

/// How a stimulus image is made: the four shading models applied to a
/// texture, or the physical reference.
///   warp: t; diffuse: t max(cos theta, 0); blackshot: diffuse but 0 where
///   t < Q(f(theta)); 2.5d: clamp(t cos(theta - Delta(t)), 0, 1);
///   physical: no texture model but the rough-surface reference
///   (relief/stimuli/reference.h) rendered at theta. The shading functions
///   and the texture renderers take only the four shading models
///   (IsShadingModel); ShadingParams::IsValid refuses kPhysical.
/// This is the one vocabulary of modes: protocols, the viewer and every
/// command use it.
enum class Mode { kWarp, kDiffuse, kBlackshot, k25D, kPhysical };

/// Every mode, in the order above.
inline constexpr Mode kAllModes[] = {
    Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D, Mode::kPhysical};
/// The four texture shading models, in the order above (the viewer's and
/// the render commands' choices).
inline constexpr Mode kShadingModes[] = {Mode::kWarp, Mode::kDiffuse,
                                         Mode::kBlackshot, Mode::k25D};

/// True for the four texture shading models, false for kPhysical.
constexpr bool IsShadingModel(Mode mode) { return mode != Mode::kPhysical; }

/// "warp", "diffuse", "blackshot", "2.5d", "physical" ("unknown" for a
/// value outside the enum).
std::string_view ModeName(Mode mode);
/// Parses a mode name exactly as written above (all five); nullopt if
/// unknown. Callers that render through a texture also check
/// IsShadingModel.
std::optional<Mode> ParseMode(std::string_view name);

/// The shape of Delta(t): the paper's equation (default) or the continuous
/// variant (docs/STIMULI.md "The four modes").
///   paper:  Delta = s sign(t - m) acos(clamp((t - m) / m, -1, 1))
///   smooth: Delta = s asin(clamp((t - m) / m, -1, 1))
/// The paper's profile jumps from -s pi/2 to +s pi/2 across t = m (and is 0
/// at t = m and for t >= 2m): texels just below and just above the median
/// split apart as theta grows, which makes the bimodal histograms of 2.5D
/// images and makes their percentiles sensitive to the texels near m.
enum class Profile { kPaper, kSmooth };
std::string_view ProfileName(Profile profile);
std::optional<Profile> ParseProfile(std::string_view name);

/// The fiducial gray value m: the texture's median (default), its mean, or
/// a given value in [0, 1] (protocol files accept (0, 1], see
/// protocols/README.md).
struct Fiducial {
  enum class Kind { kMedian, kMean, kValue };
  Kind kind = Kind::kMedian;
  double value = 0;  // used when kind == kValue
  bool operator==(const Fiducial&) const = default;
};
/// Parses "median", "mean" or a number in [0, 1]; nullopt and `why` else.
std::optional<Fiducial> ParseFiducial(std::string_view text, std::string* why);
/// "median", "mean" or the value's shortest round-trip decimal text
/// (relief::FormatNumber, the form of data files and stimulus hashes).
std::string FiducialName(const Fiducial& fiducial);

/// m <= kMinFiducial has no usable fiducial: Delta = 0 (2.5d degrades to
/// diffuse) and the user is warned.
inline constexpr double kMinFiducial = 1e-6;

/// Default Beckmann roughness alpha of the blackshot model.
inline constexpr double kDefaultRoughness = 0.3;

struct ShadingParams {
  Mode mode = Mode::k25D;
  /// 2.5D magnitude s, in [0, 1] (Figure 1 uses 0.09).
  double s = 0.09;
  Profile profile = Profile::kPaper;
  Fiducial fiducial;
  /// Blackshot: Beckmann roughness alpha = RMS |grad h|, in (0, 10].
  double roughness = kDefaultRoughness;

  /// False, with a one-line reason naming the value, for the mode
  /// `physical` (not a shading model), s outside [0, 1], a non-finite or
  /// out-of-range roughness, or a fiducial value outside [0, 1].
  bool IsValid(std::string* why) const;
};

/// The fiducial m of `texture` under `fiducial` (cached statistics).
double ResolveFiducial(const Texture& texture, const Fiducial& fiducial);

/// Delta(t) (docs/STIMULI.md "The four modes") for fiducial m and magnitude s;
/// 0 when m <= kMinFiducial. Never NaN for finite inputs.
double Delta(double t, double m, double s, Profile profile);

/// The largest |Delta| over all t: s pi / 2 for both profiles.
double MaxDelta(double s);

/// theta = acos(clamp(cos_theta, -1, 1)); NaN input gives pi/2.
double ThetaFromCos(double cos_theta);

/// Smith's (1967) shadowed fraction f(theta) of a Gaussian surface of
/// Beckmann roughness alpha > 0: 0 at theta = 0, 1 for theta >= pi/2,
/// increasing in between (docs/STIMULI.md "The four modes",
/// blackshot).
double SmithShadowFraction(double theta, double alpha);

/// The largest illumination angle with SmithShadowFraction(theta, alpha) <=
/// `fraction`, to adjacent doubles: f(theta) > fraction exactly when theta
/// is above it. 0 for negative fractions, pi/2 for fraction >= 1.
double SmithInverse(double fraction, double alpha);

/// The per-texel models in double precision, the exact reference:
double ShadeWarp(double t);
double ShadeDiffuse(double t, double theta);
/// `quantile` is Q(f(theta)) of the texture.
double ShadeBlackshot(double t, double theta, double quantile);
double Shade25D(double t, double theta, double m, double s, Profile profile);

/// Mode `params.mode` applied to texel value t of `texture` at local angle
/// theta (fiducial and quantiles from the texture's cached statistics).
/// `params.mode` must be a shading model (a programmer error aborts).
double ShadeDirect(const Texture& texture, const ShadingParams& params,
                   double t, double theta);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_SHADING_H_
