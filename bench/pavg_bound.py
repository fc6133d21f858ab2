#!/usr/bin/python3
"""pavg_bound.py -- how many of Table 4.3's ten servo P_avg one parameter set of this model can
meet within 20 %, given the relations between the tests that the model's structure fixes.

    /usr/bin/python3 bench/pavg_bound.py CAMPAIGN.json RHO_MAX [TOL]

CAMPAIGN.json is `hydrotherm campaign --tests 1-10 --params P --out DIR`'s DIR/campaign.json;
RHO_MAX the largest P9/P1 (8 kW against 12 kW, fixed reference) the model can give (measured by a
campaign at the limit of the heat balance, e.g. --set Q_out_W=0); TOL the band (default 0.2).

The relations, all measured on CAMPAIGN.json's runs and held fixed:
  - a heat step (tests 3, 4) costs the 12 kW level for the window's share of the run:
    P3 = P9 + c (P1 - P9), P4 = P10 + c' (P2 - P10);
  - the ram air saves the same in both tests that share its window (1 -> 5 and 3 -> 7; 2 -> 6
    and 4 -> 8), S >= 0, and the sine tests' saving is S' = kappa S;
  - the sine tests cost P2 = beta P1, and P10/P2 = r (P9/P1) (r at most as RHO_MAX allows).
Free: the level P1, the ratio P9/P1 up to RHO_MAX, the saving S.  The script searches a grid
over these three and prints the largest count and where it is reached.  It is a bound for
this model (the relations are its physics: the air heat set by the fan alone, quadratic loads,
a constant loss), not for any model: a law that changed the relations would change it.
"""
import json
import sys

import numpy as np

BENCH = {1: 159.13, 2: 160.47, 3: 82.18, 4: 95.15, 5: 111.18, 6: 134.15, 7: 79.94, 8: 84.26, 9: 57.64, 10: 72.18}


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    runs = {int(t["test"]): t["model"]["pavg_W"] for t in json.load(open(sys.argv[1]))["tests"]}
    missing = [t for t in BENCH if t not in runs]
    if missing:
        sys.exit("%s: no run of test(s) %s (expected tests 1-10)" % (sys.argv[1], missing))
    rho_max = float(sys.argv[2])
    tol = float(sys.argv[3]) if len(sys.argv) > 3 else 0.2
    m = runs
    c = (m[3] - m[9]) / (m[1] - m[9])
    cp = (m[4] - m[10]) / (m[2] - m[10])
    beta = m[2] / m[1]
    kappa = (m[2] - m[6]) / (m[1] - m[5])
    r = (m[10] / m[2]) / (m[9] / m[1])
    print("measured on %s: P9/P1 %.3f, P10/P2 %.3f, c %.3f, c' %.3f, P2/P1 %.3f, S %.1f / %.1f W, S'/S %.2f"
          % (sys.argv[1], m[9] / m[1], m[10] / m[2], c, cp, beta, m[1] - m[5], m[3] - m[7], kappa))
    ok = lambda p, t: abs(p / BENCH[t] - 1) <= tol + 1e-12
    best = (0, None, None)
    for a in np.linspace(80, 260, 361):
        for rho in np.linspace(0.05, rho_max, 80):
            b = beta * a
            p = {1: a, 9: rho * a, 2: b, 10: r * rho * b}
            p[3] = p[9] + c * (a - p[9])
            p[4] = p[10] + cp * (b - p[10])
            for S in np.linspace(0, 120, 241):
                p[5], p[7] = a - S, p[3] - S
                p[6], p[8] = b - kappa * S, p[4] - kappa * S
                n = sum(ok(p[t], t) for t in BENCH)
                if n > best[0]:
                    best = (n, (a, rho, S), sorted(t for t in BENCH if not ok(p[t], t)))
    n, (a, rho, S), miss = best
    print("P9/P1 up to %.3f: at most %d of 10 within %.0f %% (at P1 %.1f W, P9/P1 %.3f, S %.1f W; missing %s)"
          % (rho_max, n, 100 * tol, a, rho, S, ", ".join(map(str, miss)) or "none"))


if __name__ == "__main__":
    main()
