#!/usr/bin/env python3
"""Independent probit and logit fits (statsmodels, Debian's python3-statsmodels)
for the analysis tests: writes tests/analysis/data/glm_reference.tsv and,
with --pairs, tests/analysis/data/pairs_reference.tsv.

Run from the repository root:
  /usr/bin/python3 tests/analysis/glm_reference.py > tests/analysis/data/glm_reference.tsv
  /usr/bin/python3 tests/analysis/glm_reference.py --pairs > tests/analysis/data/pairs_reference.tsv

For each data set and link: alpha = -b0/b1 and beta = 1/b1 of
Psi(x) = F((x - alpha)/beta), their standard errors by the delta method from
the inverse observed information (the Hessian of statsmodels' discrete
Probit/Logit on the trials expanded to 0/1 rows, at the GLM optimum; IRLS
tolerance 1e-14), and the log-likelihood
(including log C(n, k)) and deviance of the binomial GLM.
"""
import sys

import numpy as np
import statsmodels.api as sm

# Bliss (1935) beetle mortality and two small synthetic data sets.
DATA = {
    "beetles": [(1.6907, 59, 6), (1.7242, 60, 13), (1.7552, 62, 18),
                (1.7842, 56, 28), (1.8113, 63, 52), (1.8369, 59, 53),
                (1.8610, 62, 61), (1.8839, 60, 60)],
    "synthetic_a": [(0.02, 40, 3), (0.05, 40, 9), (0.08, 40, 17),
                    (0.11, 40, 26), (0.14, 40, 33), (0.17, 40, 38)],
    "synthetic_b": [(-2.0, 12, 1), (-1.0, 15, 4), (0.0, 10, 5), (1.0, 14, 9),
                    (2.5, 11, 10)],
}


# Paired comparisons (a, b, a_wins, b_wins) among four shading modes.
PAIRS = [("2.5d", "diffuse", 30, 10), ("2.5d", "warp", 35, 5),
         ("diffuse", "warp", 28, 12), ("blackshot", "2.5d", 12, 28),
         ("blackshot", "diffuse", 18, 22), ("blackshot", "warp", 25, 15)]


def pairs():
    """Bradley-Terry (logit) and Thurstone Case V (probit) as binomial GLMs
    without intercept on +1/-1 item columns, the first item left out (0)."""
    out = sys.stdout
    items = []
    for a, b, _, _ in PAIRS:
        for i in (a, b):
            if i not in items:
                items.append(i)
    X = np.zeros((len(PAIRS), len(items) - 1))
    for r, (a, b, _, _) in enumerate(PAIRS):
        if items.index(a) > 0:
            X[r, items.index(a) - 1] += 1
        if items.index(b) > 0:
            X[r, items.index(b) - 1] -= 1
    y = np.array([[p[2], p[3]] for p in PAIRS])
    out.write("method\titem\tvalue\tse\tloglik\tdeviance\n")
    for method, link in (("bradley-terry", sm.families.links.logit()),
                         ("thurstone", sm.families.links.probit())):
        glm = sm.GLM(y, X, family=sm.families.Binomial(link=link)).fit(tol=1e-14)
        # Observed information (numerical Hessian of the GLM log-likelihood).
        hess = glm.model.hessian(glm.params, observed=True)
        se = np.sqrt(np.diag(np.linalg.inv(-hess)))
        out.write("\t".join([method, items[0], "0", "0", "%.17g" % glm.llf,
                              "%.17g" % glm.deviance]) + "\n")
        for j, item in enumerate(items[1:]):
            out.write("\t".join([method, item, "%.17g" % glm.params[j],
                                  "%.17g" % se[j], "%.17g" % glm.llf,
                                  "%.17g" % glm.deviance]) + "\n")


def main():
    if "--pairs" in sys.argv:
        pairs()
        return
    out = sys.stdout
    out.write("dataset\tfamily\talpha\tbeta\talpha_se\tbeta_se\tloglik\tdeviance\n")
    for name, rows in DATA.items():
        x = np.array([r[0] for r in rows])
        n = np.array([r[1] for r in rows])
        k = np.array([r[2] for r in rows])
        X = sm.add_constant(x)
        for family, link, discrete in (
                ("normal", sm.families.links.probit(), sm.Probit),
                ("logistic", sm.families.links.logit(), sm.Logit)):
            glm = sm.GLM(np.column_stack([k, n - k]), X,
                         family=sm.families.Binomial(link=link)).fit(tol=1e-14)
            xb = np.repeat(x, n)
            yb = np.concatenate([np.r_[np.ones(kk), np.zeros(nn - kk)]
                                 for nn, kk in zip(n, k)])
            b0, b1 = glm.params
            # Observed information at the GLM optimum, from the 0/1 model.
            hess = discrete(yb, sm.add_constant(xb)).hessian(glm.params)
            cov = np.linalg.inv(-hess)
            alpha, beta = -b0 / b1, 1.0 / b1
            ga = np.array([-1.0 / b1, b0 / b1 ** 2])
            gb = np.array([0.0, -1.0 / b1 ** 2])
            out.write("\t".join([name, family] + ["%.17g" % v for v in (
                alpha, beta, np.sqrt(ga @ cov @ ga), np.sqrt(gb @ cov @ gb),
                glm.llf, glm.deviance)]) + "\n")


if __name__ == "__main__":
    main()
