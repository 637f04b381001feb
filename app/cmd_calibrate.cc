// relief calibrate: fit s so that 2.5D texture mapping fed with the
// 40-degree reference image follows the reference's contrast curve.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

#include "calibration_fit.h"
#include "command.h"
#include "reference_flags.h"
#include "relief/stimuli/calibration.h"
#include "relief/stimuli/statistics.h"
#include "util.h"

namespace relief::app {

namespace {

struct CalibrateFlags {
  ReferenceFlags reference;
  std::string theta = "10:80:10";
  std::string profile = "paper";
  std::string fiducial = "median";
  bool fit_fiducial = false;
  bool relative = false;
  std::string out;
};

int RunCalibrate(const CalibrateFlags& f) {
  const std::vector<double> thetas = ParseNumberList(f.theta, "--theta");
  CheckReferenceAngles(thetas, "--theta");
  CalibrationOptions options;
  options.shading.mode = stimuli::Mode::k25D;
  const auto profile = stimuli::ParseProfile(f.profile);
  if (!profile) {
    throw UsageError("--profile '" + f.profile + "' is not paper or smooth");
  }
  options.shading.profile = *profile;
  std::string why;
  const auto fiducial = stimuli::ParseFiducial(f.fiducial, &why);
  if (!fiducial) throw UsageError("--fiducial: " + why);
  options.shading.fiducial = *fiducial;
  options.fit_fiducial = f.fit_fiducial;
  options.relative = f.relative;
  ReferenceSetup setup = MakeReferenceSetup(f.reference);

  std::string source;
  const stimuli::TexturePtr texture = FortyDegreeTexture(setup, &source);
  const stimuli::PlaneStatistics plane(texture);
  std::vector<double> all_targets;
  std::vector<bool> used;
  for (double theta : thetas) {
    const stimuli::ReferenceResult r = RenderReference(setup, theta);
    const stimuli::ImageStatistics st =
        stimuli::ComputeStatistics(r.pixels, {}, {});
    used.push_back(st.contrast.has_value());
    all_targets.push_back(st.contrast.value_or(0.0));
    if (st.contrast) {
      options.theta_deg.push_back(theta);
      options.target_contrast.push_back(*st.contrast);
    } else {
      WarnOnce("the reference contrast is undefined at theta = " +
               stimuli::FormatStatistic(theta) + " (median 0); left out");
    }
  }
  if (!options.IsValid(&why)) throw UsageError(why);
  const CalibrationResult fit = FitCalibration(plane, options);
  for (const std::string& w : fit.warnings) WarnOnce(w);

  // The paper's s for comparison, with the same fiducial.
  stimuli::ShadingParams paper = options.shading;
  paper.s = 0.09;
  if (options.fit_fiducial) {
    paper.fiducial.kind = stimuli::Fiducial::Kind::kMedian;
  }
  using stimuli::FormatStatistic;
  std::printf("# relief calibrate: surface %s, 2.5D (%s profile) fed with %s\n",
              setup.name.c_str(), f.profile.c_str(), source.c_str());
  std::printf("s\t%s\n", FormatStatistic(fit.s).c_str());
  std::printf("s_se\t%s\n", FormatStatistic(fit.s_se).c_str());
  std::printf("fiducial\t%s\n", FormatStatistic(fit.fiducial).c_str());
  std::printf("fiducial_se\t%s\n", FormatStatistic(fit.fiducial_se).c_str());
  std::printf("fiducial_fitted\t%d\n", f.fit_fiducial ? 1 : 0);
  std::printf("rss\t%s\n", FormatStatistic(fit.rss).c_str());
  std::printf("rms_residual\t%s\n", FormatStatistic(fit.rms).c_str());
  std::printf("residuals\t%s\n", f.relative ? "log_ratio" : "difference");
  std::printf("paper_s\t0.09\n");
  std::printf("# %s\n", fit.brief_report.c_str());
  std::string table =
      "theta_deg\treference_contrast\tfitted_contrast\tresidual\t"
      "paper_s_contrast\n";  // residual as fitted (difference or log ratio)
  size_t k = 0;
  for (size_t i = 0; i < thetas.size(); ++i) {
    const std::optional<double> at_paper = plane.At(paper, thetas[i]).contrast;
    std::optional<double> ref, fitted, residual;
    if (used[i]) {
      ref = all_targets[i];
      fitted = fit.fitted_contrast[k];
      residual = fit.residual[k];
      ++k;
    }
    table += FormatStatistic(thetas[i]) + "\t" + FormatStatistic(ref) + "\t" +
             FormatStatistic(fitted) + "\t" + FormatStatistic(residual) + "\t" +
             FormatStatistic(at_paper) + "\n";
  }
  std::printf("%s", table.c_str());
  if (!f.out.empty()) WriteFileAtomic(f.out, table);
  return 0;
}

}  // namespace

Command AddCalibrateCommand(CLI::App& parent) {
  auto flags = std::make_shared<CalibrateFlags>();
  CLI::App* app = parent.add_subcommand(
      "calibrate",
      "Fit the 2.5D magnitude s (Ceres least squares; optionally the "
      "fiducial) so that 2.5D texture mapping of the 40-degree reference "
      "image follows the reference's contrast curve over theta.");
  AddReferenceFlags(app, &flags->reference);
  app->add_option("--theta", flags->theta,
                  "angles of the contrast curves, degrees in [0, 89.5]")
      ->capture_default_str();
  app->add_option("--profile", flags->profile,
                  "shape of Delta(t): paper or smooth")
      ->capture_default_str();
  app->add_option("--fiducial", flags->fiducial,
                  "fiducial m: median, mean or a value in [0, 1] (the start "
                  "with --fit-fiducial)")
      ->capture_default_str();
  app->add_flag("--fit-fiducial", flags->fit_fiducial,
                "fit the fiducial m as well as s");
  app->add_flag("--relative", flags->relative,
                "residuals log(2.5D contrast / reference contrast) instead of "
                "their difference: relative errors, so that the explosion "
                "near grazing does not dominate");
  app->add_option("--out", flags->out,
                  "also write the residual table as TSV to this file");
  app->footer(
      "Prints s, its standard error (from (J^T J)^-1 scaled by RSS/(n-p)), "
      "the fiducial, and per angle the reference contrast, the fitted 2.5D "
      "contrast, the residual and the contrast at the paper's s = 0.09. "
      "The 2.5D statistics are computed from the texel values in double "
      "precision (relief/stimuli/calibration.h).\nExit status: 0 success, 2 "
      "bad "
      "input, 1 internal error.");
  return {app, [flags] { return RunCalibrate(*flags); }};
}

}  // namespace relief::app
