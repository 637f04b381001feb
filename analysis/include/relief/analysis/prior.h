// Priors for the psychometric fits (`relief analyse --prior`), after
// psignifit 4 (Schuett, Harmeling, Macke & Wichmann 2016): with a prior the
// fits are maximum a posteriori and the intervals posterior intervals
// (docs/ANALYSIS.md "Priors").
//
// The default prior of every curve, from its tested levels x_min..x_max
// (their logs for weibull, positive levels only) with range R = x_max -
// x_min and smallest gap G between adjacent levels:
//   threshold  1 on [x_min, x_max], a raised-cosine fall-off to 0 over R/2
//              on either side
//   width      (the x distance from F = 0.05 to F = 0.95; log units for
//              weibull) 1 on [2G, R], a raised cosine from 0 at G and to 0
//              at 3R
//   lapse      Beta(1, 10) when free
//   guess      Beta(1, 10) when free
//   k          flat (tanpower; its bounds)
// The prior's support also bounds the parameters, so every estimate and
// every posterior interval is finite.
#ifndef RELIEF_ANALYSIS_PRIOR_H_
#define RELIEF_ANALYSIS_PRIOR_H_

#include <string>

#include "relief/base/status.h"

namespace relief::analysis {

/// The prior of one parameter.
struct ParameterPrior {
  enum class Shape {
    kDefault,  // the default prior of that parameter (see above)
    kFlat,     // no prior term: flat within the parameter's bounds
    kWindow,   // 1 on [lo, hi], raised-cosine fall-offs fall_lo, fall_hi
    kNormal,   // Normal(mean, sd)
    kBeta,     // Beta(a, b), a, b >= 1 (rates only)
  };
  Shape shape = Shape::kDefault;
  double lo = 0.0, hi = 0.0, fall_lo = 0.0, fall_hi = 0.0;
  double mean = 0.0, sd = 1.0;
  double a = 1.0, b = 1.0;
};

/// What `--prior` selected.
struct PriorOptions {
  /// false: maximum likelihood, no prior (`--prior none`).
  bool enabled = false;
  /// "none", "default" or the file it was read from.
  std::string source = "none";
  /// threshold and width in the units of x (their natural logs for
  /// weibull); k the tanpower exponent.
  ParameterPrior threshold, width, lapse, guess, k;
  bool IsValid(std::string* why) const;
};

/// `--prior default`: every parameter's default prior.
PriorOptions DefaultPrior();

/// Reads a prior file (TOML): optional tables [threshold], [width],
/// [lapse], [guess], [k], each with `shape` = "default", "flat", "window"
/// (`range` = [lo, hi], optional `falloff` = [below, above], default half
/// the range each), "normal" (`mean`, `sd`) or "beta" (`a`, `b`, rates
/// only). A parameter without a table keeps its default prior. Errors name
/// the file, line and key (kInvalidInput).
Result<PriorOptions> ReadPriorFile(const std::string& path);

/// "none", "default" or a file name, as `--prior` takes it.
Result<PriorOptions> ParsePriorOption(const std::string& text);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_PRIOR_H_
