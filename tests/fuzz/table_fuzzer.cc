// libFuzzer target: the analysis input reader (analysis::ReadInputs: trial
// logs, aggregated x/n/k tables, paired-comparison tables, detected from
// the header) on any file, and the fits of what it accepts: never NaN,
// never a crash (docs/ANALYSIS.md "Uncertainty and fit quality").
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "relief/analysis/data_input.h"
#include "relief/analysis/paired_scaling.h"
#include "relief/analysis/psychometric_fit.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

void CheckFinite(const relief::analysis::Estimate& e, const char* what) {
  for (const auto& v : {e.value, e.se, e.lo, e.hi}) {
    if (v && !std::isfinite(*v)) {
      relief::fuzz::Fail(std::string(what) + " is not finite");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace relief::analysis;
  const std::string path = relief::fuzz::WriteInput(data, size, "table.tsv");
  InputData in;
  std::string error;
  if (!ReadInputs(InputOptions(), {path}, &in, &error)) {
    if (error.empty()) relief::fuzz::Fail("rejected without a reason");
    if (error.find('\n') != std::string::npos) {
      relief::fuzz::Fail("error is not one line: " + error);
    }
    return 0;
  }
  if (in.kind == InputKind::kPaired) {
    ScalingOptions o;
    o.threads = 1;
    const ScalingResult r = FitScaling(o, in.pairs);
    for (const ScaleValue& v : r.items) CheckFinite(v.value, "scale value");
    if (!std::isfinite(r.loglik)) relief::fuzz::Fail("scaling loglik");
    return 0;
  }
  for (const CurveGroup& g : in.groups) {
    PsychometricFitOptions o;
    o.threads = 1;
    o.band_points = 5;
    if (!in.has_theta) o.models = {ThetaModel::kIndependent};
    const PsychometricSummary s = FitPsychometric(o, g.curves);
    for (const ModelFit& m : s.models) {
      if (!std::isfinite(m.loglik)) relief::fuzz::Fail("model loglik");
      CheckFinite(m.kappa, "kappa");
      CheckFinite(m.k, "k");
      for (const CurveFit& c : m.curves) {
        CheckFinite(c.threshold, "threshold");
        CheckFinite(c.slope, "slope");
        CheckFinite(c.beta, "beta");
      }
    }
  }
  return 0;
}
