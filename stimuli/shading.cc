#include "relief/stimuli/shading.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "relief/base/check.h"
#include "relief/base/format.h"
#include "relief/base/text.h"
#include "relief/stimuli/texture.h"

namespace relief::stimuli {

std::string_view ModeName(Mode mode) {
  switch (mode) {
    case Mode::kWarp:
      return "warp";
    case Mode::kDiffuse:
      return "diffuse";
    case Mode::kBlackshot:
      return "blackshot";
    case Mode::k25D:
      return "2.5d";
    case Mode::kPhysical:
      return "physical";
  }
  return "unknown";
}

std::optional<Mode> ParseMode(std::string_view name) {
  for (Mode m : kAllModes) {
    if (ModeName(m) == name) return m;
  }
  return std::nullopt;
}

std::string_view ProfileName(Profile profile) {
  return profile == Profile::kPaper ? "paper" : "smooth";
}

std::optional<Profile> ParseProfile(std::string_view name) {
  if (name == "paper") return Profile::kPaper;
  if (name == "smooth") return Profile::kSmooth;
  return std::nullopt;
}

std::optional<Fiducial> ParseFiducial(std::string_view text, std::string* why) {
  Fiducial f;
  if (text == "median") return f;
  if (text == "mean") {
    f.kind = Fiducial::Kind::kMean;
    return f;
  }
  double v = 0;
  const auto [ptr, ec] =
      std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    *why =
        "fiducial '" + std::string(text) + "' is not median, mean or a number";
    return std::nullopt;
  }
  if (!(v >= 0.0 && v <= 1.0)) {
    *why = "fiducial " + std::string(text) + " is outside [0, 1]";
    return std::nullopt;
  }
  f.kind = Fiducial::Kind::kValue;
  f.value = v;
  return f;
}

std::string FiducialName(const Fiducial& fiducial) {
  switch (fiducial.kind) {
    case Fiducial::Kind::kMedian:
      return "median";
    case Fiducial::Kind::kMean:
      return "mean";
    case Fiducial::Kind::kValue:
      return ::relief::FormatNumber(fiducial.value);
  }
  return "median";
}

bool ShadingParams::IsValid(std::string* why) const {
  why = ReasonSink(why);
  if (!IsShadingModel(mode)) {
    *why =
        "mode 'physical' is rendered by the rough-surface reference, not "
        "by a shading model";
    return false;
  }
  if (!(s >= 0.0 && s <= 1.0)) {
    *why = "s = " + ::relief::FormatShortest(s) + " is outside [0, 1]";
    return false;
  }
  if (!(roughness > 0.0 && roughness <= 10.0)) {
    *why = "roughness = " + ::relief::FormatShortest(roughness) +
           " is outside (0, 10]";
    return false;
  }
  if (fiducial.kind == Fiducial::Kind::kValue &&
      !(fiducial.value >= 0.0 && fiducial.value <= 1.0)) {
    *why = "fiducial = " + ::relief::FormatShortest(fiducial.value) +
           " is outside [0, 1]";
    return false;
  }
  return true;
}

double ResolveFiducial(const Texture& texture, const Fiducial& fiducial) {
  switch (fiducial.kind) {
    case Fiducial::Kind::kMedian:
      return texture.Median();
    case Fiducial::Kind::kMean:
      return texture.Mean();
    case Fiducial::Kind::kValue:
      return fiducial.value;
  }
  return texture.Median();
}

double Delta(double t, double m, double s, Profile profile) {
  if (!(m > kMinFiducial)) return 0.0;
  const double x = std::clamp((t - m) / m, -1.0, 1.0);
  if (profile == Profile::kSmooth) return s * std::asin(x);
  const double d = t - m;
  const double sign = d > 0 ? 1.0 : (d < 0 ? -1.0 : 0.0);
  return s * sign * std::acos(x);
}

double MaxDelta(double s) { return s * M_PI / 2; }

double ThetaFromCos(double cos_theta) {
  if (std::isnan(cos_theta)) return M_PI / 2;
  return std::acos(std::clamp(cos_theta, -1.0, 1.0));
}

double SmithShadowFraction(double theta, double alpha) {
  if (!(theta > 0.0)) return 0.0;
  if (theta >= M_PI / 2) return 1.0;
  const double a = 1.0 / (alpha * std::tan(theta));
  // Lambda(a) = (erf(a) - 1)/2 + exp(-a^2)/(2 a sqrt(pi)), with erf(a) - 1
  // written as -erfc(a) so that large a does not cancel.
  const double lambda =
      0.5 * (std::exp(-a * a) / (a * std::sqrt(M_PI)) - std::erfc(a));
  const double f = 1.0 - (1.0 - 0.5 * std::erfc(a)) / (1.0 + lambda);
  return std::clamp(f, 0.0, 1.0);
}

double SmithInverse(double fraction, double alpha) {
  if (!(fraction >= 0.0)) return 0.0;
  if (fraction >= 1.0) return M_PI / 2;
  double lo = 0.0, hi = M_PI / 2;
  // Bisection to adjacent doubles for the largest theta with f(theta) <=
  // fraction: f is increasing on (0, pi/2) (and 0 to double precision near
  // 0, so even fraction = 0 has a positive answer).
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    if (SmithShadowFraction(mid, alpha) > fraction) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  return lo;
}

double ShadeWarp(double t) { return t; }

double ShadeDiffuse(double t, double theta) {
  return t * std::max(std::cos(theta), 0.0);
}

double ShadeBlackshot(double t, double theta, double quantile) {
  return t < quantile ? 0.0 : ShadeDiffuse(t, theta);
}

double Shade25D(double t, double theta, double m, double s, Profile profile) {
  return std::clamp(t * std::cos(theta - Delta(t, m, s, profile)), 0.0, 1.0);
}

double ShadeDirect(const Texture& texture, const ShadingParams& params,
                   double t, double theta) {
  switch (params.mode) {
    case Mode::kWarp:
      return ShadeWarp(t);
    case Mode::kDiffuse:
      return ShadeDiffuse(t, theta);
    case Mode::kBlackshot:
      return ShadeBlackshot(
          t, theta,
          texture.Quantile(SmithShadowFraction(theta, params.roughness)));
    case Mode::k25D:
      return Shade25D(t, theta, ResolveFiducial(texture, params.fiducial),
                      params.s, params.profile);
    case Mode::kPhysical:
      break;
  }
  RELIEF_CHECK(false, "ShadeDirect: 'physical' is not a shading model");
  return t;
}

}  // namespace relief::stimuli
