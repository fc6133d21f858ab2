"""Sweeps on a process pool, the lag study and calibration from Python,
against in-process runs and the CLI."""
import json

import numpy as np
import pandas as pd

import hydrotherm as ht
from conftest import run_cli, scenario_path


def test_sweep_on_a_process_pool():
    """Each worker builds its own world: the pool's metrics are those of the
    same runs made here, one by one."""
    sc = ht.Scenario(scenario_path("test01.yaml"), set={"duration_s": 120})
    df = ht.sweep(sc, jobs=2, K_P=[0.5, 1.0, 2.0], K_I=[0.01, 0.05])
    assert len(df) == 6
    assert df.attrs["units"]["K_P"] == ht.keys().loc["K_P", "unit"]
    assert df.attrs["units"]["pavg_W"] == "W"
    for _, row in df.iterrows():
        w = sc.with_(K_P=row["K_P"], K_I=row["K_I"]).world()
        w.run()
        m = w.metrics()
        for k in ("ess_K", "emax_K", "pavg_W", "E_in_J", "steps", "rhs_evals"):
            assert row[k] == m[k] or (np.isnan(row[k]) and np.isnan(m[k])), k
    ms = ht.run_many([sc, sc.with_(K_P=2.0, K_I=0.05)], jobs=2)
    assert ms[1]["pavg_W"] == df[(df.K_P == 2.0) & (df.K_I == 0.05)]["pavg_W"].iloc[0]
    w = sc.world()
    w.run()
    assert ms[0] == w.metrics()


def test_lag_sweep_equals_cli(cli, tmp_path):
    out = tmp_path / "lag.csv"
    run_cli(cli, "lag", "--actuator", "fan", "--sweep-J", "--values", "1e-3,1e-2", "--csv", str(out))
    want = pd.read_csv(out)
    got = ht.lag_sweep("fan", "J", [1e-3, 1e-2], jobs=2)
    assert list(got["status"]) == ["HT_OK"] * 2
    # the CLI's CSV prints 9 significant digits
    for a, b in (("J_kgm2", "value"), ("lag_s", "lag_s"), ("phase_deg", "phase_deg"),
                 ("amplitude_rpm", "amplitude_rpm"), ("mean_rpm", "mean_rpm")):
        assert np.allclose(want[a], got[b], rtol=1e-8, atol=0), a
    one = ht.lag("fan")
    assert one["converged"] and 0.1 < one["lag_s"] < 0.5
    # the package's defaults are the library's, which the CLI's help shows too
    d = ht.lag_defaults()
    import subprocess, re
    help_text = subprocess.run([str(cli), "lag", "--help"], capture_output=True, text=True).stdout
    for opt, key in (("--offset-V", "offset_V"), ("--amplitude-V", "amp_V"),
                     ("--freq-Hz", "freq_Hz"), ("--t-max", "t_max_s")):
        m = re.search(re.escape(opt) + r" [^\n]*(?:\n {20,}[^\n]*)*?\(default: ([0-9.e+-]+)\)", help_text)
        assert m and float(m.group(1)) == d[key], (opt, d)
    assert ht.lag("fan", freq_Hz=d["freq_Hz"]) == one


def test_calibrate_against_a_log_equals_cli(cli, tmp_path):
    """A log made by a run with Q_out_W = 1700 W; the fit from 1400 W finds it,
    and its values are those of `hydrotherm calibrate` on the same file."""
    scen = tmp_path / "short.yaml"
    scen.write_text("name: short\nduration_s: 300\n")
    truth = ht.Scenario(str(scen)).set(Q_out_W=1700).run(every=500)
    log = tmp_path / "bench.log.csv"
    truth[["t_s", "T_engine_K"]].to_csv(log, index=False, float_format="%.10g")
    targets = tmp_path / "targets.yaml"
    targets.write_text(
        "name: q_out\n"
        "parameters:\n  Q_out_W: {lo: 500, hi: 3000, initial: 1400}\n"
        "measurements:\n"
        "  - {name: Te, scenario: short.yaml, series: bench.log.csv, signal: T_engine_K,"
        " column: T_engine_K, sigma: 0.01}\n")
    fit = ht.calibrate(targets, jobs=2)
    q = fit.params.loc["Q_out_W"]
    assert abs(q["value"] - 1700) < 3 * q["stderr"] + 1.0
    assert fit.summary["cost_final"] < fit.summary["cost_initial"]
    assert "Te" in fit.series
    assert {"t_s"} <= set(fit.series["Te"].columns)
    rep = tmp_path / "rep.json"
    run_cli(cli, "calibrate", str(targets), "--jobs", "2", "--report", str(rep))
    want = json.loads(rep.read_text())
    assert want["parameters"]["Q_out_W"]["value"] == q["value"]
    assert want["cost_final"] == fit.summary["cost_final"]
    over = tmp_path / "fit.yaml"
    fit.write_overlay(over)
    assert ht.Scenario(str(scen), params=str(over))["Q_out_W"] == q["value"]
