#!/usr/bin/python3
"""sine_bound.py -- a lower bound on the e_ss any law can reach on a sine-reference test: the
engine cannot cool faster than with all its cooling on, so a reference that falls faster than
that leaves an error no law removes.

    /usr/bin/python3 bench/sine_bound.py HYDROTHERM SCENARIO.yaml [--set K=V ...]

HYDROTHERM is the built CLI (build/hydrotherm), SCENARIO a sine test (T_ref_amplitude_K > 0),
the --set options the plant (e.g. --set eps=0.483).  Two open-loop runs of the plant with every
valve full open (control = 1, u_fan0_V = u_pump0_V = 10: on poppet valves both duties 1):

  1. from the scenario's own initial state, for its duration: the full-cooling rest T_full
     (the mean of T_e over the last 10 %);
  2. from T_e0 = the reference's top + 3 K (the radiator at the same share of the engine's rise
     over ambient as at rest in run 1) until it is within 0.05 K of T_full: the fastest descent
     Phi(s), T_e s seconds into the relaxation.

The bound.  With more cooling the engine is never warmer (the plant is monotone in the
cooling), and under full cooling the fast states (fan speed, radiator) sit on their
full-cooling values within seconds, so from a given T_e the lowest T_e any law can reach d
seconds later is Phi(s0 + d), Phi(s0) = T_e (the relaxation curve shifted; below T_full: the
start itself, a valid lower bound as the engine then warms).  A law keeping |T_e - T_ref| <= E
starts any fall at T_e(t_a) >= T_ref(t_a) - E; then Phi from there must stay <= T_ref + E over
the next period.  E_min(t_a) is the least E for which it does (bisection: the condition only
gets easier with E), and the bound is the largest E_min over the start phases t_a (a grid of
600 over one period).  What it leaves out (each would raise the bound, so it stays a bound):
the fan's spin-up and the radiator's own lag after a change of command, and a radiator colder
than its full-cooling value (it is not: any other command leaves it warmer).

Prints T_full, the fastest descent rate at the reference's mean and the bound; no file is
written.  Nothing here is asserted by a test (bench/README.md).
"""
import math
import os
import subprocess
import sys
import tempfile

import numpy as np


def read_results(path):
    """The results CSV of `hydrotherm run --out` (its '#' header lines skipped): {column: array}."""
    with open(path) as f:
        lines = [ln for ln in f if not ln.startswith("#")]
    names = lines[0].strip().split(",")
    data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


def config_values(exe, scenario, sets):
    """The scalar keys of the scenario with the sets: the defaults `hydrotherm params` lists, the
    scenario file's top-level `key: number` lines over them, the --set K=V over those."""
    out = subprocess.run([exe, "params"], capture_output=True, text=True, check=True).stdout
    v = {}
    for ln in out.splitlines():
        p = ln.split()
        if len(p) >= 3 and p[1] == "=":
            try:
                v[p[0]] = float(p[2])
            except ValueError:
                pass
    with open(scenario) as f:
        for ln in f:
            k, sep, val = ln.partition(":")
            if sep and not ln[0].isspace() and not ln.startswith("#"):
                try:
                    v[k.strip()] = float(val.split("#")[0])
                except ValueError:
                    pass
    for i, a in enumerate(sets):
        if a == "--set" and i + 1 < len(sets):
            k, _, val = sets[i + 1].partition("=")
            v[k] = float(val)
        elif a.startswith("--") and a != "--set":
            sys.exit("sine_bound.py: %s: only --set K=V options are read (the plant's keys)" % a)
    return v


def run(exe, scenario, sets, extra, tmp, name):
    out = os.path.join(tmp, name + ".csv")
    cmd = [exe, "run", scenario] + sets + ["--set", "control=1", "--set", "u_fan0_V=10", "--set", "u_pump0_V=10"]
    cmd += extra + ["--out", out, "-q"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("sine_bound.py: %s failed:\n%s" % (" ".join(cmd), r.stderr))
    return read_results(out)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    exe, scenario, sets = sys.argv[1], sys.argv[2], sys.argv[3:]
    cv = config_values(exe, scenario, sets)
    key = lambda k: cv[k]
    T_off, A, P = key("T_ref_offset_K"), key("T_ref_amplitude_K"), key("T_ref_period_s")
    T_amb, dur = key("T_amb_K"), key("duration_s")
    if not A > 0:
        sys.exit("sine_bound.py: %s has T_ref_amplitude_K = %g: expected a sine test (> 0)" % (scenario, A))
    with tempfile.TemporaryDirectory() as tmp:
        r1 = run(exe, scenario, sets, [], tmp, "rest")
        t, Te, Tr = r1["t_s"], r1["T_engine_K"], r1["T_radiator_K"]
        last = t >= 0.9 * t[-1]
        T_full, Tr_full = Te[last].mean(), Tr[last].mean()
        share = (Tr_full - T_amb) / (T_full - T_amb)
        T0 = T_off + A + 3.0
        r2 = run(exe, scenario, sets, ["--set", "T_engine0_K=%.6f" % T0,
                                       "--set", "T_radiator0_K=%.6f" % (T_amb + share * (T0 - T_amb)),
                                       "--set", "duration_s=%g" % dur], tmp, "fall")
    s, phi = r2["t_s"], r2["T_engine_K"]
    # the curve from where it first falls below the reference's top + 2 K (the start's own
    # transients over) to its end; made strictly decreasing for the inverse
    k0 = int(np.argmax(phi <= T_off + A + 2.0))
    s, phi = s[k0:] - s[k0], np.minimum.accumulate(phi[k0:])
    if phi[-1] > T_full + 0.05:
        print("note: the relaxation ended %.3f K above T_full (run longer for the last part)" % (phi[-1] - T_full))
    keep = np.concatenate(([True], np.diff(phi) < 0))
    s, phi = s[keep], phi[keep]

    def lowest(Tstart, d):
        """the lowest T_e d seconds after T_e = Tstart (array d)"""
        if Tstart <= phi[-1]:
            return np.full_like(d, Tstart)
        s0 = np.interp(-Tstart, -phi, s)
        return np.interp(s0 + d, s, phi, right=phi[-1])

    d = np.linspace(0.0, P, 1201)

    def ok(ta, E):
        ref = T_off + A * np.sin(2 * math.pi * (ta + d) / P)
        return np.all(lowest(T_off + A * math.sin(2 * math.pi * ta / P) - E, d) <= ref + E + 1e-12)

    worst, t_worst = 0.0, 0.0
    for ta in np.linspace(0.0, P, 600, endpoint=False):
        lo, hi = 0.0, 2 * A + 5.0
        if ok(ta, lo):
            continue
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if ok(ta, mid) else (mid, hi)
        if hi > worst:
            worst, t_worst = hi, ta
    rate_mid = -np.interp(-T_off, -phi, np.gradient(phi, s))
    print("%s %s" % (os.path.basename(scenario), " ".join(sets) or "(no sets)"))
    print("  full cooling at rest: T_e %.3f K (radiator %.3f K); the reference spans %.3f .. %.3f K"
          % (T_full, Tr_full, T_off - A, T_off + A))
    print("  fastest descent at T_e = %.2f K: %.4f K/s; the reference falls at up to %.4f K/s"
          % (T_off, rate_mid, 2 * math.pi * A / P))
    print("  bound: no law keeps |T_e - T_ref| below %.3f K (worst fall starting at phase %.1f s of %g s)"
          % (worst, t_worst, P))


if __name__ == "__main__":
    main()
