// The inputs of the numerical stress tests (docs/PERFORMANCE.md
// "Targets", numerical stability), shared by the CPU cases
// (shading_stress_test.cc) and the GL cases (gl_stress_test.cc): textures that
// hold every 8-bit and 16-bit level and the special float values, fiducials
// from 0 to 1 (0 and 1e-7 included), s in {0, 1e-6, 0.09, 1}, both profiles,
// and angles at 0, 90 and 180 degrees, one ulp around each, and a sweep.
#ifndef RELIEF_TESTS_STRESS_STRESS_CASES_H_
#define RELIEF_TESTS_STRESS_STRESS_CASES_H_

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "relief/stimuli/shading.h"
#include "relief/stimuli/texture.h"

namespace relief::stress {

using stimuli::Mode;
using stimuli::ShadingParams;
using stimuli::TexturePtr;

/// 256 x 1 (8-bit) or 256 x 256 (16-bit): every level once, in order.
inline TexturePtr AllLevels(int bits) {
  const int levels = 1 << bits;
  std::vector<double> v(levels);
  for (int k = 0; k < levels; ++k) v[k] = double(k) / double(levels - 1);
  std::string error;
  const int w = 256, h = levels / 256;
  return stimuli::Texture::FromGray(
      "all " + std::to_string(bits) + "-bit levels", w, h, std::move(v),
      bits == 8 ? stimuli::SampleFormat::kUInt8
                : stimuli::SampleFormat::kUInt16,
      &error);
}

/// The fiducial of FloatSpecials() given as a value (its median is
/// another case).
inline constexpr double kSpecialFiducial = 0.3;

/// A float texture of the values where the formulas change: 0, the
/// smallest doubles and floats, m and 2m and their neighbours for m =
/// kSpecialFiducial, 1 and its neighbour.
inline TexturePtr FloatSpecials() {
  const double m = kSpecialFiducial;
  const double up = 1.0, down = 0.0;
  std::vector<double> v = {0.0,
                           std::numeric_limits<double>::denorm_min(),
                           1e-300,
                           double(std::numeric_limits<float>::denorm_min()),
                           double(std::numeric_limits<float>::min()),
                           1e-7,
                           std::nextafter(m, down),
                           m,
                           std::nextafter(m, up),
                           std::nextafter(2 * m, down),
                           2 * m,
                           std::nextafter(2 * m, up),
                           0.5,
                           std::nextafter(1.0, down),
                           1.0,
                           1.0};
  std::string error;
  const int n = int(v.size());
  return stimuli::Texture::FromGray("float specials", n, 1, std::move(v),
                                    stimuli::SampleFormat::kFloat, &error);
}

/// Saturated and tiny colours (the channel gains c/t are large where t is
/// small).
inline TexturePtr ColorSpecials() {
  const double tiny = 1e-7;
  std::vector<double> rgb = {
      1, 0,    0,   0,   1,   0, 0,     0, 1,   1,   1,    1, 0, 0,
      0, 1,    1,   0,   0,   1, 1,     1, 0,   1,   tiny, 0, 0, 0,
      0, tiny, 0.5, 0.5, 0.5, 1, 0.999, 1, 0.2, 0.9, 0.1,  0, 0, 1e-300};
  std::string error;
  const int n = int(rgb.size() / 3);
  return stimuli::Texture::FromRgb("colour specials", n, 1, rgb,
                                   stimuli::SampleFormat::kFloat, &error);
}

inline std::vector<TexturePtr> StressTextures() {
  return {AllLevels(8), AllLevels(16), FloatSpecials(), ColorSpecials()};
}

/// Fiducials as values, from 0 to 1 (the texture's median and mean are
/// added by StressParams).
inline std::vector<double> StressFiducials() {
  return {0.0,
          1e-7,
          stimuli::kMinFiducial,
          std::nextafter(stimuli::kMinFiducial, 1.0),
          1e-3,
          1.0 / 255,
          0.25,
          kSpecialFiducial,
          127.5 / 255,
          254.0 / 255,
          std::nextafter(1.0, 0.0),
          1.0};
}

inline std::vector<double> StressS() { return {0.0, 1e-6, 0.09, 1.0}; }

/// Light angles in degrees: 0, 90, 180 and one ulp (of the double angle)
/// around each, inside [0, 180].
inline std::vector<double> EdgeThetasDeg() {
  return {0.0,
          std::numeric_limits<double>::denorm_min(),
          std::nextafter(90.0, 0.0),
          90.0,
          std::nextafter(90.0, 180.0),
          std::nextafter(180.0, 0.0),
          180.0};
}

/// The edges and a sweep from 0 to 180 degrees in steps of 2.5.
inline std::vector<double> StressThetasDeg() {
  std::vector<double> t = EdgeThetasDeg();
  for (int i = 0; i <= 72; ++i) t.push_back(2.5 * i);
  // 90 (1 + s) for s = 0.09 and 1, where 2.5D becomes certainly dark.
  for (double s : {0.09, 1.0}) {
    const double edge = 90.0 * (1.0 + s);
    t.push_back(std::nextafter(edge, 0.0));
    t.push_back(edge);
    t.push_back(std::nextafter(edge, 180.0));
  }
  for (double& x : t) x = std::fmin(x, 180.0);
  return t;
}

/// Every mode with every parameter that changes it: 2.5d for every
/// fiducial (values, median, mean), s and profile; blackshot for three
/// roughnesses; warp and diffuse once.
inline std::vector<ShadingParams> StressParams() {
  std::vector<ShadingParams> out;
  ShadingParams p;
  p.mode = Mode::kWarp;
  out.push_back(p);
  p.mode = Mode::kDiffuse;
  out.push_back(p);
  p.mode = Mode::kBlackshot;
  for (double r : {0.01, 0.3, 10.0}) {
    p.roughness = r;
    out.push_back(p);
  }
  p = ShadingParams();
  p.mode = Mode::k25D;
  std::vector<stimuli::Fiducial> fiducials;
  fiducials.push_back({stimuli::Fiducial::Kind::kMedian, 0});
  fiducials.push_back({stimuli::Fiducial::Kind::kMean, 0});
  for (double m : StressFiducials()) {
    fiducials.push_back({stimuli::Fiducial::Kind::kValue, m});
  }
  for (const stimuli::Fiducial& f : fiducials) {
    for (double s : StressS()) {
      for (stimuli::Profile profile :
           {stimuli::Profile::kPaper, stimuli::Profile::kSmooth}) {
        p.fiducial = f;
        p.s = s;
        p.profile = profile;
        out.push_back(p);
      }
    }
  }
  return out;
}

/// The parameters used with every 16-bit level (65,536 texels, where the
/// whole of StressParams() would take too long): every mode, blackshot at
/// roughness 0.3, 2.5d with the paper's profile at s = 0.09 and 1 for the
/// median and the unusable fiducial 1e-7, and the smooth profile at s = 1.
inline std::vector<ShadingParams> Stress16BitParams() {
  std::vector<ShadingParams> params;
  for (const ShadingParams& p : StressParams()) {
    const bool median = p.fiducial.kind == stimuli::Fiducial::Kind::kMedian;
    const bool keep =
        p.mode != Mode::k25D ||
        (p.profile == stimuli::Profile::kPaper && (p.s == 0.09 || p.s == 1.0) &&
         (median || (p.fiducial.kind == stimuli::Fiducial::Kind::kValue &&
                     p.fiducial.value == 1e-7))) ||
        (p.profile == stimuli::Profile::kSmooth && p.s == 1.0 && median);
    if (keep && !(p.mode == Mode::kBlackshot && p.roughness != 0.3)) {
      params.push_back(p);
    }
  }
  return params;
}

/// The angles used with every 16-bit level: the edges, 60 and 95 degrees.
inline std::vector<double> Stress16BitThetasDeg() {
  std::vector<double> thetas = EdgeThetasDeg();
  for (double t : {60.0, 95.0}) thetas.push_back(t);
  return thetas;
}

inline std::string Describe(const ShadingParams& p) {
  std::string d(stimuli::ModeName(p.mode));
  if (p.mode == Mode::k25D) {
    char buf[160];
    std::snprintf(buf, sizeof buf, " s=%.17g m=%s profile=%s", p.s,
                  stimuli::FiducialName(p.fiducial).c_str(),
                  std::string(stimuli::ProfileName(p.profile)).c_str());
    d += buf;
  } else if (p.mode == Mode::kBlackshot) {
    d += " roughness=" + std::to_string(p.roughness);
  }
  return d;
}

}  // namespace relief::stress

#endif  // RELIEF_TESTS_STRESS_STRESS_CASES_H_
