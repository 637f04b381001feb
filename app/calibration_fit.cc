#include "calibration_fit.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <cmath>
#include <memory>
#include <vector>

#include "relief/base/check.h"

namespace relief::app {

namespace {

// Residuals c_2.5d(theta_i; s, m) - target_i; false where the model's
// contrast is undefined (p50 = 0), which Ceres treats as an infeasible step.
struct ContrastResidual {
  const stimuli::PlaneStatistics* plane;
  const CalibrationOptions* options;

  bool Evaluate(double s, double m, double* residuals) const {
    stimuli::ShadingParams params = options->shading;
    params.s = s;
    if (options->fit_fiducial) {
      params.fiducial.kind = stimuli::Fiducial::Kind::kValue;
      params.fiducial.value = m;
    }
    for (size_t i = 0; i < options->theta_deg.size(); ++i) {
      const stimuli::PlanePoint p = plane->At(params, options->theta_deg[i]);
      if (!p.contrast) return false;
      if (options->relative) {
        if (!(*p.contrast > 0)) return false;
        residuals[i] = std::log(*p.contrast / options->target_contrast[i]);
      } else {
        residuals[i] = *p.contrast - options->target_contrast[i];
      }
    }
    return true;
  }

  bool operator()(double const* const* parameters, double* residuals) const {
    const double m = options->fit_fiducial ? parameters[1][0] : 0.0;
    return Evaluate(parameters[0][0], m, residuals);
  }
};

// The pieces of FitCalibration, around one model and its residual buffer.
class Calibration {
 public:
  Calibration(const stimuli::PlaneStatistics& plane,
              const CalibrationOptions& options)
      : options_(options),
        model_{&plane, &options},
        n_(options.theta_deg.size()),
        r_(n_) {}

  // The sum of squared residuals at (s, m); false where undefined.
  bool CostAt(double s, double m, double* cost) {
    if (!model_.Evaluate(s, m, r_.data())) return false;
    *cost = 0;
    for (double v : r_) *cost += v * v;
    return true;
  }

  // Evaluable with the neighbours of central differences (the paper's
  // profile can make p50 = 0 nearby, where the contrast is undefined).
  bool Usable(double s, double m) {
    double c;
    for (int ks = -1; ks <= 1; ++ks) {
      for (int km = -1; km <= 1; ++km) {
        if (!options_.fit_fiducial && km != 0) continue;
        const double ss = s + ks * std::max(1e-3 * s, 1e-6);
        const double mm = m + km * std::max(1e-3 * m, 1e-6);
        if (!CostAt(ss, mm, &c)) return false;
      }
    }
    return true;
  }

  // The start: the best point of a scan (the cost has kinks where texels
  // swap order, so a local method alone can stop early). Its cost, or
  // HUGE_VAL when no point is usable; *s and *m start at the options'.
  double Scan(double m0, double* s, double* m) {
    double best = HUGE_VAL;
    const int m_steps = options_.fit_fiducial ? 10 : 0;
    for (int km = -m_steps; km <= m_steps; ++km) {
      const double mm = m0 * (1.0 + 0.02 * km);
      if (!(mm > 0.01 && mm <= 1.0)) continue;
      for (int k = 0; k <= 100; k += options_.fit_fiducial ? 2 : 1) {
        const double ss = k / 100.0;
        double c;
        if (CostAt(ss, mm, &c) && c < best && Usable(ss, mm)) {
          best = c;
          *s = ss;
          *m = mm;
        }
      }
    }
    return best;
  }

  // Ceres from (*s, *m), within the bounds; glog silenced.
  ceres::Solver::Summary Solve(double* s, double* m) const {
    ceres::NumericDiffOptions diff;
    diff.relative_step_size = 1e-3;
    auto* cost = new ceres::DynamicNumericDiffCostFunction<ContrastResidual,
                                                           ceres::CENTRAL>(
        new ContrastResidual(model_), ceres::TAKE_OWNERSHIP, diff);
    cost->AddParameterBlock(1);
    if (options_.fit_fiducial) cost->AddParameterBlock(1);
    cost->SetNumResiduals(int(n_));
    ceres::Problem problem;
    std::vector<double*> blocks = {s};
    if (options_.fit_fiducial) blocks.push_back(m);
    problem.AddResidualBlock(cost, nullptr, blocks);
    problem.SetParameterLowerBound(s, 0, 0.0);
    problem.SetParameterUpperBound(s, 0, 1.0);
    if (options_.fit_fiducial) {
      problem.SetParameterLowerBound(m, 0, 0.01);
      problem.SetParameterUpperBound(m, 0, 1.0);
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.max_num_iterations = 200;
    solver.function_tolerance = 1e-12;
    solver.parameter_tolerance = 1e-10;
    solver.logging_type = ceres::SILENT;
    solver.num_threads = 1;
    ceres::Solver::Summary summary;
    // Ceres reports failed evaluations through glog at ERROR; this fit
    // reports them as a warning instead.
    const int saved = FLAGS_minloglevel;
    FLAGS_minloglevel = google::GLOG_FATAL;
    ceres::Solve(solver, &problem, &summary);
    FLAGS_minloglevel = saved;
    return summary;
  }

  // The fitted contrasts, residuals, RSS and RMS at result->s, fiducial.
  void FillFitted(CalibrationResult* result) {
    result->fitted_contrast.assign(n_, 0.0);
    result->residual.assign(n_, 0.0);
    if (model_.Evaluate(result->s, result->fiducial, r_.data())) {
      for (size_t i = 0; i < n_; ++i) {
        result->residual[i] = r_[i];
        result->fitted_contrast[i] =
            options_.relative ? options_.target_contrast[i] * std::exp(r_[i])
                              : r_[i] + options_.target_contrast[i];
        result->rss += r_[i] * r_[i];
      }
    }
    result->rms = std::sqrt(result->rss / double(n_));
  }

  // Standard errors: sigma^2 (J^T J)^-1 with sigma^2 = RSS / (n - p) and J
  // by central differences at the solution (what Ceres' covariance would
  // compute from the same residuals, without its failure modes here).
  void StandardErrors(CalibrationResult* result) const {
    const double s = result->s, m = result->fiducial;
    const size_t p = options_.fit_fiducial ? 2 : 1;
    const bool at_bound = s <= 0.0 || s >= 1.0;
    if (at_bound) result->warnings.push_back("s is at a bound of [0, 1]");
    const double dof = double(n_) - double(p);
    std::vector<double> jac(n_ * p);
    bool jac_ok = dof > 0 && !at_bound;
    for (size_t k = 0; k < p && jac_ok; ++k) {
      const double x = k == 0 ? s : m;
      const double h = std::max(1e-3 * std::abs(x), 1e-6);
      std::vector<double> rp(n_), rm(n_);
      jac_ok = k == 0 ? model_.Evaluate(s + h, m, rp.data()) &&
                            model_.Evaluate(s - h, m, rm.data())
                      : model_.Evaluate(s, m + h, rp.data()) &&
                            model_.Evaluate(s, m - h, rm.data());
      for (size_t i = 0; i < n_ && jac_ok; ++i) {
        jac[i * p + k] = (rp[i] - rm[i]) / (2 * h);
      }
    }
    if (jac_ok) {
      double a = 0, b = 0, c = 0;  // J^T J = [[a, b], [b, c]]
      for (size_t i = 0; i < n_; ++i) {
        a += jac[i * p] * jac[i * p];
        if (p == 2) {
          b += jac[i * p] * jac[i * p + 1];
          c += jac[i * p + 1] * jac[i * p + 1];
        }
      }
      const double sigma2 = result->rss / dof;
      if (p == 1 && a > 0) {
        result->s_se = std::sqrt(sigma2 / a);
      } else if (p == 2) {
        const double det = a * c - b * b;
        if (det > 1e-300 * std::max(1.0, a * c)) {
          result->s_se = std::sqrt(sigma2 * c / det);
          result->fiducial_se = std::sqrt(sigma2 * a / det);
        }
      }
    }
    if (!result->s_se && !at_bound) {
      result->warnings.push_back(
          "standard errors undefined (no degrees of freedom, a singular "
          "Jacobian or an undefined contrast next to the solution)");
    }
  }

 private:
  const CalibrationOptions& options_;
  ContrastResidual model_;
  size_t n_;
  std::vector<double> r_;
};

}  // namespace

bool CalibrationOptions::IsValid(std::string* why) const {
  why = ReasonSink(why);
  const size_t params = fit_fiducial ? 2 : 1;
  if (theta_deg.size() != target_contrast.size() ||
      theta_deg.size() < params + 1) {
    *why = "calibration needs at least " + std::to_string(params + 1) +
           " angles with a defined reference contrast";
    return false;
  }
  for (size_t i = 0; i < theta_deg.size(); ++i) {
    if (!std::isfinite(theta_deg[i]) || !std::isfinite(target_contrast[i])) {
      *why = "calibration angles and targets must be finite";
      return false;
    }
    if (relative && !(target_contrast[i] > 0)) {
      *why = "relative residuals need reference contrasts > 0";
      return false;
    }
  }
  if (shading.mode != stimuli::Mode::k25D) {
    *why = "calibration fits the 2.5d mode";
    return false;
  }
  return shading.IsValid(why);
}

CalibrationResult FitCalibration(const stimuli::PlaneStatistics& plane,
                                 const CalibrationOptions& options) {
  CalibrationResult result;
  Calibration fit(plane, options);
  const double m0 =
      stimuli::ResolveFiducial(plane.texture(), options.shading.fiducial);
  double s = options.shading.s, m = m0;
  const double best = fit.Scan(m0, &s, &m);
  result.start_s = s;
  if (!(best < HUGE_VAL)) {
    result.warnings.push_back(
        "no s in [0, 1] gives a defined 2.5D contrast at every angle");
    result.s = s;
    result.fiducial = m;
    return result;
  }
  const double start_m = m;
  const ceres::Solver::Summary summary = fit.Solve(&s, &m);
  result.iterations = int(summary.iterations.size());
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.brief_report = summary.BriefReport();
  double final_cost;
  if (!summary.IsSolutionUsable() || !fit.CostAt(s, m, &final_cost) ||
      final_cost > best) {
    result.warnings.push_back("Ceres did not improve on the scan's start (" +
                              summary.message + "); the start is reported");
    s = result.start_s;
    m = start_m;
  } else if (!result.converged) {
    result.warnings.push_back("the fit did not converge: " + summary.message);
  }
  result.s = s;
  result.fiducial = m;
  fit.FillFitted(&result);
  fit.StandardErrors(&result);
  return result;
}

}  // namespace relief::app
