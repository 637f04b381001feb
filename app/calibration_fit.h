// The calibration of s (relief calibrate, relief figures): least squares
// with Ceres so that the 2.5D contrast curve of a texture (the 40-degree
// reference image) follows a target contrast curve (the reference's) over
// theta. Its source, calibration_fit.cc, is the only file of app/ that
// includes Ceres' headers (analysis/internal/mle.cc and
// analysis/population.cc are the others in the project).
#ifndef RELIEF_APP_CALIBRATION_FIT_H_
#define RELIEF_APP_CALIBRATION_FIT_H_

#include <optional>
#include <string>
#include <vector>

#include "relief/stimuli/calibration.h"
#include "relief/stimuli/shading.h"

namespace relief::app {

struct CalibrationOptions {
  /// Angles (degrees) and the target contrast at each; angles where the
  /// target is undefined are left out by the caller.
  std::vector<double> theta_deg;
  std::vector<double> target_contrast;
  /// Mode 2.5d with its profile; the fiducial is fixed, or the starting
  /// value of the fit when fit_fiducial.
  stimuli::ShadingParams shading;
  /// Fit also the fiducial m (as a value in (0, 1]).
  bool fit_fiducial = false;
  /// Residuals log(fitted / target) instead of fitted - target: every angle
  /// weighs by its relative error, so that the explosion of the contrast
  /// near grazing does not dominate the fit. Targets must then be > 0.
  bool relative = false;

  /// False with a one-line reason otherwise (at least 2 angles, one more
  /// than the parameters; finite targets; a valid 2.5d shading).
  bool IsValid(std::string* why) const;
};

struct CalibrationResult {
  double s = 0;
  /// Standard error of s: sqrt of the diagonal of (J^T J)^-1 RSS / (n - p),
  /// the usual least-squares estimate, with J by central differences at the
  /// solution; nullopt where it is undefined (singular J, no degrees of
  /// freedom, s at a bound).
  std::optional<double> s_se;
  double fiducial = 0;  // the m used (fitted or fixed)
  std::optional<double> fiducial_se;
  /// Sum of squared residuals (fitted - target, or log(fitted / target)
  /// when relative) and their RMS.
  double rss = 0;
  double rms = 0;
  /// Per angle: the fitted 2.5D contrast and the residual.
  std::vector<double> fitted_contrast;
  std::vector<double> residual;
  /// Where the fit started: the best s (and m) of a coarse scan.
  double start_s = 0;
  int iterations = 0;
  bool converged = false;
  std::string brief_report;  // Ceres' one-line summary
  std::vector<std::string> warnings;
};

/// Fits s in [0, 1] (and m in [0.01, 1]): a scan (s over [0, 1] in steps of
/// 0.01; with the fiducial, 0.02 and m within +-20% of its start) picks the
/// best start whose contrasts are defined, and Ceres' Levenberg-Marquardt
/// with central-difference derivatives (step 1e-3 relative; percentiles are
/// piecewise smooth in s) refines it; the scan's point is kept, with a
/// warning, when Ceres cannot improve on it. `plane` holds the texture.
/// Options must be valid.
CalibrationResult FitCalibration(const stimuli::PlaneStatistics& plane,
                                 const CalibrationOptions& options);

}  // namespace relief::app

#endif  // RELIEF_APP_CALIBRATION_FIT_H_
