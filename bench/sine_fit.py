#!/usr/bin/python3
"""sine_fit.py -- how a run follows its sine reference: least-squares sines fitted to the engine
temperature and the error over the last quarter of a results CSV.

    /usr/bin/python3 bench/sine_fit.py RESULTS.csv [PERIOD_S]

RESULTS.csv is a `hydrotherm run ... --out F` file (its '#' header lines skipped); PERIOD_S the
reference's period (default 300 s, the thesis's).  Prints, for the last quarter of the run: the
largest |e| (the run's e_ss) and where in the period it falls, the amplitude of the error's sine,
the amplitude and phase of T_e's sine against the reference's (positive: ahead), the fan's mean
command share (the duty on poppet valves, u_fan_V / 10 on servo valves) and the shares of it at
full and at zero, and the mean hydraulic power of both rotors.  No file is written; nothing here
is asserted by a test.
"""
import sys

import numpy as np
import pandas as pd


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    f = sys.argv[1]
    period = float(sys.argv[2]) if len(sys.argv) == 3 else 300.0
    d = pd.read_csv(f, comment="#")
    d = d[d.t_s >= 0.75 * d.t_s.iloc[-1]]
    t = d.t_s.to_numpy()
    w = 2 * np.pi / period
    X = np.c_[np.sin(w * t), np.cos(w * t), np.ones_like(t)]

    def fit(y):
        c = np.linalg.lstsq(X, y, rcond=None)[0]
        return np.hypot(c[0], c[1]), np.degrees(np.arctan2(c[1], c[0]))

    e = d.e_K.to_numpy()
    i = int(np.argmax(np.abs(e)))
    e_amp, _ = fit(e)
    ref_amp, ref_ph = fit(d.T_ref_K.to_numpy())
    te_amp, te_ph = fit(d.T_engine_K.to_numpy())
    duty = d.duty_fan.to_numpy() if "duty_fan" in d else d.u_fan_V.to_numpy() / 10.0
    print(f"{f}: last quarter from {t[0]:.0f} s")
    print(f"  max |e| {abs(e[i]):.3f} K at t = {t[i]:.1f} s ({(t[i] % period) / period * 360:.0f} deg of the period, "
          f"e {e[i]:+.3f} K); the error's sine {e_amp:.3f} K")
    print(f"  T_e's sine {te_amp:.3f} K at {te_ph - ref_ph:+.1f} deg against the reference's {ref_amp:.3f} K")
    print(f"  fan command share mean {duty.mean():.3f}, at full {np.mean(duty >= 0.999):.2f}, at zero {np.mean(duty <= 0.001):.2f}")
    print(f"  power {d.power_W.mean():.1f} W (fan {d.power_fan_W.mean():.1f} W, pump {d.power_pump_W.mean():.1f} W)")


if __name__ == "__main__":
    main()
