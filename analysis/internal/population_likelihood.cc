#include "population_likelihood.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "relief/base/check.h"

namespace relief::analysis::internal {
namespace {

constexpr double kPsiMin = 1e-12;
constexpr double kPsiMax = 1.0 - 1e-12;
// log thresholds beyond this are treated as constant (exp would overflow).
constexpr double kEtaMax = 300.0;
constexpr double kLog2Pi = 1.8378770664093454836;
constexpr double kHuge = 1e300;

}  // namespace

void WeibullAtLogThreshold(const PopulationCell& c, double eta, double beta,
                           double* f, double* df_deta, double* df_dlogbeta) {
  // F = 1 - exp(-w), w = ln 2 (x / threshold)^beta: F = 1/2 at the
  // threshold. The same function as EvaluateAtThreshold's weibull case
  // (tests hold them equal), written on log x and log threshold with two
  // exponentials and no pow, because the population fits evaluate it
  // millions of times.
  if (!(c.x > 0)) {
    *f = *df_deta = *df_dlogbeta = 0.0;
    return;
  }
  const double t = beta * (c.log_x - eta);
  const double w = t < 700.0 ? std::log(2.0) * std::exp(t) : kHuge;
  const double e = w < 745.0 ? std::exp(-w) : 0.0;
  *f = w < 1e-3 ? -std::expm1(-w) : 1.0 - e;
  *df_deta = -e * w * beta;
  *df_dlogbeta = e * w * t;
}

namespace {

// One observer's log-likelihood at z with the compact gradient: entries
// 0..6 the shared natural parameters, 7 the observer's log-spread; the
// gradient with respect to z; and the expected information of z (without
// the prior's identity).
struct CondOut {
  double ll = 0.0;
  std::array<double, 8> g{};
  double gz[2] = {0.0, 0.0};
  double info[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
};

void Conditional(const PopulationModel& model, int observer, const double* p,
                 const double z[2], bool want_grad, bool want_info,
                 CondOut* out) {
  const double s1 = p[kSdLogKappa], s2 = p[kSdK];
  const double sw = std::sin(p[kCorrAngle]), cw = std::cos(p[kCorrAngle]);
  const double zk = sw * z[0] + cw * z[1];
  const double log_kappa = p[kMuLogKappa] + s1 * z[0];
  const double k = p[kMuK] + s2 * zk;
  const double log_beta = p[model.BetaIndex(observer)];
  const double beta = std::exp(log_beta);
  const double guess = p[kGuess], lapse = p[kLapse];
  const double range = 1.0 - guess - lapse;
  double ll = 0.0;
  // Sums over cells of dl/deta and dl/deta * log_tan (eta = log threshold),
  // and of the expected information of eta times 1, lt, lt^2.
  double a0 = 0.0, a1 = 0.0, dlb = 0.0, dg = 0.0, dl = 0.0;
  double i0 = 0.0, i1 = 0.0, i2 = 0.0;
  for (const PopulationCell& c : model.observers[observer]) {
    const double eta_raw = log_kappa - k * c.log_tan;
    const double eta = std::clamp(eta_raw, -kEtaMax, kEtaMax);
    // F and its derivatives with respect to eta and log beta.
    double f, df_deta, df_dlogbeta;
    if (model.family == Family::kWeibull) {
      WeibullAtLogThreshold(c, eta, beta, &f, &df_deta, &df_dlogbeta);
    } else {
      const double threshold = std::exp(eta);
      const SigmoidAtThreshold s =
          EvaluateAtThreshold(model.family, c.x, threshold, beta);
      f = s.f;
      df_deta = s.df_dthreshold * threshold;
      df_dlogbeta = s.df_dbeta * beta;
    }
    const double raw = guess + range * f;
    const double psi = std::clamp(raw, kPsiMin, kPsiMax);
    ll += c.log_choose;
    if (c.k > 0) ll += c.k * std::log(psi);
    if (c.k < c.n) ll += (c.n - c.k) * std::log(1.0 - psi);
    if (!want_grad && !want_info) continue;
    const bool inside = raw == psi;
    const double dpsi_deta = eta == eta_raw ? range * df_deta : 0.0;
    if (want_grad && inside) {
      const double dl_dpsi = c.k / psi - (c.n - c.k) / (1.0 - psi);
      const double d_eta = dl_dpsi * dpsi_deta;
      a0 += d_eta;
      a1 += d_eta * c.log_tan;
      dlb += dl_dpsi * range * df_dlogbeta;
      dg += dl_dpsi * (1.0 - f);
      dl += dl_dpsi * (-f);
    }
    if (want_info) {
      const double info = c.n * dpsi_deta * dpsi_deta / (psi * (1.0 - psi));
      i0 += info;
      i1 += info * c.log_tan;
      i2 += info * c.log_tan * c.log_tan;
    }
  }
  out->ll = ll;
  if (want_grad) {
    out->g = {a0, -a1, a0 * z[0], -a1 * zk, -a1 * s2 * (cw * z[0] - sw * z[1]),
              dg, dl,  dlb};
    out->gz[0] = a0 * s1 - a1 * s2 * sw;
    out->gz[1] = -a1 * s2 * cw;
  }
  if (want_info) {
    // d eta / d z = (s1 - lt s2 sw, -lt s2 cw).
    out->info[0][0] =
        s1 * s1 * i0 - 2 * s1 * s2 * sw * i1 + s2 * s2 * sw * sw * i2;
    out->info[0][1] = -s1 * s2 * cw * i1 + s2 * s2 * sw * cw * i2;
    out->info[1][0] = out->info[0][1];
    out->info[1][1] = s2 * s2 * cw * cw * i2;
  }
}

// The node z of rule point j.
void Node(const ObserverRule& rule, const ProductRule& nodes, int j,
          double z[2]) {
  const double t1 = std::sqrt(2.0) * nodes.t1[j];
  const double t2 = std::sqrt(2.0) * nodes.t2[j];
  z[0] = rule.centre[0] + rule.scale[0][0] * t1 + rule.scale[0][1] * t2;
  z[1] = rule.centre[1] + rule.scale[1][0] * t1 + rule.scale[1][1] * t2;
}

double LogDetScale(const ObserverRule& rule) {
  const double det =
      rule.scale[0][0] * rule.scale[1][1] - rule.scale[0][1] * rule.scale[1][0];
  return std::log(std::fabs(det));
}

// Log weights a_j = log(node weight) + log L_i(z_j) of every node, and the
// compact gradients when asked.
void NodeTerms(const PopulationModel& model, int observer, const double* p,
               const ObserverRule& rule, const ProductRule& nodes,
               bool want_grad, std::vector<double>* a,
               std::vector<std::array<double, 8>>* g,
               std::vector<std::array<double, 2>>* zs) {
  const int m = static_cast<int>(nodes.log_w.size());
  const double base = std::log(2.0) + LogDetScale(rule) - kLog2Pi;
  a->resize(m);
  if (want_grad) g->resize(m);
  if (zs) zs->resize(m);
  for (int j = 0; j < m; ++j) {
    double z[2];
    Node(rule, nodes, j, z);
    CondOut c;
    Conditional(model, observer, p, z, want_grad, false, &c);
    (*a)[j] = base + nodes.log_w[j] - 0.5 * (z[0] * z[0] + z[1] * z[1]) + c.ll;
    if (want_grad) (*g)[j] = c.g;
    if (zs) (*zs)[j] = {z[0], z[1]};
  }
}

}  // namespace

PopulationCell MakeCell(double x, int n, int k, double log_tan) {
  PopulationCell c;
  c.x = x;
  c.n = n;
  c.k = k;
  c.log_tan = log_tan;
  c.log_x = x > 0 ? std::log(x) : 0.0;
  c.log_choose =
      std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0);
  return c;
}

void GaussHermite(int q, std::vector<double>* nodes,
                  std::vector<double>* weights) {
  RELIEF_CHECK(q >= 1, "Gauss-Hermite needs at least one node");
  nodes->assign(q, 0.0);
  weights->assign(q, 0.0);
  const double pim4 = std::pow(M_PI, -0.25);
  // Roots of the degree-q Hermite polynomial, largest first, by Newton's
  // method on the orthonormal recurrence from asymptotic first guesses;
  // the weights are 2 / (q H'_q-normalised)^2.
  const int half = (q + 1) / 2;
  double z = 0.0;
  for (int i = 0; i < half; ++i) {
    if (i == 0) {
      z = std::sqrt(2.0 * q + 1) - 1.85575 * std::pow(2.0 * q + 1, -1.0 / 6);
    } else if (i == 1) {
      z -= 1.14 * std::pow(q, 0.426) / z;
    } else if (i == 2) {
      z = 1.86 * z - 0.86 * (*nodes)[0];
    } else if (i == 3) {
      z = 1.91 * z - 0.91 * (*nodes)[1];
    } else {
      z = 2.0 * z - (*nodes)[i - 2];
    }
    double pp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p1 = pim4, p2 = 0.0;
      for (int j = 1; j <= q; ++j) {
        const double p3 = p2;
        p2 = p1;
        p1 = z * std::sqrt(2.0 / j) * p2 - std::sqrt((j - 1.0) / j) * p3;
      }
      pp = std::sqrt(2.0 * q) * p2;
      const double step = p1 / pp;
      z -= step;
      if (std::fabs(step) < 1e-15 * std::max(1.0, std::fabs(z))) break;
    }
    (*nodes)[i] = z;
    (*nodes)[q - 1 - i] = -z;
    (*weights)[i] = 2.0 / (pp * pp);
    (*weights)[q - 1 - i] = (*weights)[i];
  }
  if (q % 2 == 1) (*nodes)[q / 2] = 0.0;
}

ProductRule::ProductRule(int points) : q(points) {
  std::vector<double> t, w;
  GaussHermite(points, &t, &w);
  for (int i = 0; i < points; ++i) {
    for (int j = 0; j < points; ++j) {
      t1.push_back(t[i]);
      t2.push_back(t[j]);
      log_w.push_back(std::log(w[i]) + std::log(w[j]) + t[i] * t[i] +
                      t[j] * t[j]);
    }
  }
}

const ProductRule& RuleOf(int q) {
  RELIEF_CHECK(q >= 1 && q <= 25, "product rules have 1 to 25 nodes");
  static const std::vector<ProductRule> rules = [] {
    std::vector<ProductRule> r;
    for (int i = 1; i <= 25; ++i) r.emplace_back(i);
    return r;
  }();
  return rules[q - 1];
}

void RandomEffects(const double* params, const double z[2], double u[2]) {
  const double sw = std::sin(params[kCorrAngle]);
  const double cw = std::cos(params[kCorrAngle]);
  u[0] = params[kSdLogKappa] * z[0];
  u[1] = params[kSdK] * (sw * z[0] + cw * z[1]);
}

double ConditionalLogLik(const PopulationModel& model, int observer,
                         const double* params, const double z[2],
                         double* grad_params, double grad_z[2]) {
  CondOut c;
  Conditional(model, observer, params, z, grad_params || grad_z, false, &c);
  if (grad_params) {
    for (int j = 0; j < kFirstLogBeta; ++j) grad_params[j] += c.g[j];
    grad_params[model.BetaIndex(observer)] += c.g[7];
  }
  if (grad_z) {
    grad_z[0] = c.gz[0];
    grad_z[1] = c.gz[1];
  }
  return c.ll;
}

namespace {

// g(z) = log L_i(z) - |z|^2 / 2, the log of the integrand up to a constant;
// *c gets the conditional log-likelihood, its gradients and (with `info`)
// the expected information of z.
double LogIntegrand(const PopulationModel& model, int observer,
                    const double* params, const double z[2], CondOut* c,
                    bool info) {
  Conditional(model, observer, params, z, true, info, c);
  return c->ll - 0.5 * (z[0] * z[0] + z[1] * z[1]);
}

// The mode of g from the start's centre (the origin if it is not finite)
// by Fisher scoring with step halving; *c is g's evaluation there.
void FindMode(const PopulationModel& model, int observer, const double* params,
              const ObserverRule& start, double z[2], CondOut* c) {
  z[0] = start.centre[0];
  z[1] = start.centre[1];
  if (!std::isfinite(z[0]) || !std::isfinite(z[1])) z[0] = z[1] = 0.0;
  double f = LogIntegrand(model, observer, params, z, c, true);
  for (int it = 0; it < 100; ++it) {
    const double g0 = c->gz[0] - z[0], g1 = c->gz[1] - z[1];
    const double h00 = c->info[0][0] + 1.0;
    const double h01 = c->info[0][1];
    const double h11 = c->info[1][1] + 1.0;
    const double det = h00 * h11 - h01 * h01;
    double d0 = (h11 * g0 - h01 * g1) / det;
    double d1 = (h00 * g1 - h01 * g0) / det;
    if (!std::isfinite(d0) || !std::isfinite(d1)) break;
    bool moved = false;
    for (int half = 0; half < 40; ++half) {
      const double zn[2] = {z[0] + d0, z[1] + d1};
      CondOut cn;
      const double fn = LogIntegrand(model, observer, params, zn, &cn, true);
      if (fn >= f - 1e-12 * std::fabs(f)) {
        moved = fn > f || (d0 == 0 && d1 == 0);
        z[0] = zn[0];
        z[1] = zn[1];
        f = fn;
        *c = cn;
        break;
      }
      d0 *= 0.5;
      d1 *= 0.5;
    }
    if (!moved || std::fabs(d0) + std::fabs(d1) < 1e-10) break;
  }
}

// The negative Hessian of g at the mode z (h[0][0], h[0][1], h[1][1]): by
// central differences of the analytic gradient, or the expected
// information plus the prior's identity (from c, g's evaluation at z) where
// that is not positive definite.
void ModeCurvature(const PopulationModel& model, int observer,
                   const double* params, const double z[2], const CondOut& c,
                   double h[2][2]) {
  const double step = 1e-4;
  double hobs[2][2];
  for (int j = 0; j < 2; ++j) {
    double zp[2] = {z[0], z[1]}, zm[2] = {z[0], z[1]};
    zp[j] += step;
    zm[j] -= step;
    CondOut cp, cm;
    LogIntegrand(model, observer, params, zp, &cp, false);
    LogIntegrand(model, observer, params, zm, &cm, false);
    for (int i = 0; i < 2; ++i) {
      const double gp = cp.gz[i] - zp[i], gm = cm.gz[i] - zm[i];
      hobs[i][j] = -(gp - gm) / (2 * step);
    }
  }
  hobs[0][1] = hobs[1][0] = 0.5 * (hobs[0][1] + hobs[1][0]);
  const double det_obs = hobs[0][0] * hobs[1][1] - hobs[0][1] * hobs[0][1];
  if (std::isfinite(det_obs) && hobs[0][0] > 1e-8 && det_obs > 1e-12) {
    h[0][0] = hobs[0][0];
    h[0][1] = hobs[0][1];
    h[1][1] = hobs[1][1];
  } else {
    h[0][0] = c.info[0][0] + 1.0;
    h[0][1] = c.info[0][1];
    h[1][1] = c.info[1][1] + 1.0;
  }
}

// The rule centred at z and scaled by B = R^-T, where H = R R^T (R lower
// triangular) is the negative Hessian h.
ObserverRule LaplaceRule(const double z[2], const double h[2][2]) {
  const double r00 = std::sqrt(h[0][0]);
  const double r10 = h[0][1] / r00;
  const double r11 = std::sqrt(std::max(h[1][1] - r10 * r10, 1e-12));
  ObserverRule rule;
  rule.centre[0] = z[0];
  rule.centre[1] = z[1];
  rule.scale[0][0] = 1.0 / r00;
  rule.scale[0][1] = -r10 / (r00 * r11);
  rule.scale[1][0] = 0.0;
  rule.scale[1][1] = 1.0 / r11;
  return rule;
}

// Two rounds of moving the rule to the conditional mean and scaling it by
// a square root of the conditional covariance (both by `refine`); a round
// whose moments are not usable stops there.
void RefineRule(const PopulationModel& model, int observer,
                const double* params, const ProductRule& refine,
                ObserverRule* rule) {
  for (int it = 0; it < 2; ++it) {
    double mean[2], cov[2][2];
    ConditionalMoments(model, observer, params, *rule, refine, mean, cov);
    // cov = L L^T (L lower); any square root of cov scales the rule.
    if (!(cov[0][0] > 1e-12) || !std::isfinite(mean[0]) ||
        !std::isfinite(mean[1])) {
      break;
    }
    const double l00 = std::sqrt(cov[0][0]);
    const double l10 = cov[1][0] / l00;
    const double rest = cov[1][1] - l10 * l10;
    if (!(rest > 1e-12) || !std::isfinite(rest)) break;
    rule->centre[0] = mean[0];
    rule->centre[1] = mean[1];
    rule->scale[0][0] = l00;
    rule->scale[0][1] = 0.0;
    rule->scale[1][0] = l10;
    rule->scale[1][1] = std::sqrt(rest);
  }
}

}  // namespace

ObserverRule AdaptRule(const PopulationModel& model, int observer,
                       const double* params, const ObserverRule& start,
                       const ProductRule* refine) {
  // g(z) = log L_i(z) - |z|^2 / 2 is maximised by Fisher scoring; the rule
  // is placed at its mode, scaled by the curvature there, then (with
  // `refine`) moved to the conditional moments.
  double z[2];
  CondOut c;
  FindMode(model, observer, params, start, z, &c);
  double h[2][2];
  ModeCurvature(model, observer, params, z, c, h);
  ObserverRule rule = LaplaceRule(z, h);
  if (!refine || refine->q < 3) return rule;
  RefineRule(model, observer, params, *refine, &rule);
  return rule;
}

double MarginalLogLik(const PopulationModel& model, int observer,
                      const double* params, const ObserverRule& rule,
                      const ProductRule& nodes, double* grad) {
  std::vector<double> a;
  std::vector<std::array<double, 8>> g;
  NodeTerms(model, observer, params, rule, nodes, grad != nullptr, &a, &g,
            nullptr);
  const double top = *std::max_element(a.begin(), a.end());
  double sum = 0.0;
  for (double& v : a) {
    v = std::exp(v - top);
    sum += v;
  }
  if (grad) {
    std::array<double, 8> acc{};
    for (size_t j = 0; j < a.size(); ++j) {
      const double pi = a[j] / sum;
      for (int e = 0; e < 8; ++e) acc[e] += pi * g[j][e];
    }
    for (int e = 0; e < kFirstLogBeta; ++e) grad[e] += acc[e];
    grad[model.BetaIndex(observer)] += acc[7];
  }
  return top + std::log(sum);
}

void ConditionalMoments(const PopulationModel& model, int observer,
                        const double* params, const ObserverRule& rule,
                        const ProductRule& nodes, double mean[2],
                        double cov[2][2]) {
  std::vector<double> a;
  std::vector<std::array<double, 8>> g;
  std::vector<std::array<double, 2>> zs;
  NodeTerms(model, observer, params, rule, nodes, false, &a, &g, &zs);
  const double top = *std::max_element(a.begin(), a.end());
  double sum = 0.0;
  for (double& v : a) {
    v = std::exp(v - top);
    sum += v;
  }
  mean[0] = mean[1] = 0.0;
  for (size_t j = 0; j < a.size(); ++j) {
    mean[0] += a[j] / sum * zs[j][0];
    mean[1] += a[j] / sum * zs[j][1];
  }
  cov[0][0] = cov[0][1] = cov[1][0] = cov[1][1] = 0.0;
  for (size_t j = 0; j < a.size(); ++j) {
    const double d0 = zs[j][0] - mean[0], d1 = zs[j][1] - mean[1];
    const double pi = a[j] / sum;
    cov[0][0] += pi * d0 * d0;
    cov[0][1] += pi * d0 * d1;
    cov[1][1] += pi * d1 * d1;
  }
  cov[1][0] = cov[0][1];
}

}  // namespace relief::analysis::internal
