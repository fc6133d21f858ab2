"""Python results against the C program's: the same scenario run by
`hydrotherm run` (CSV, metrics JSON) and `hydrotherm linearize` (JSON) and by
the package give the same numbers, bit for bit."""
import json
import math
import os

import numpy as np
import pytest

import hydrotherm as ht
from conftest import run_cli, scenario_path


def fmt10(v):
    """The results CSV's rule: %.10g (plugin/output/results.c)."""
    return "%.10g" % v


def same_text(ours, theirs):
    if ours == theirs:
        return True
    # C prints a NaN with its sign bit as -nan
    return ours == "nan" and theirs in ("nan", "-nan")


def compare_with_csv(df, csv_path):
    import pandas as pd
    csv = pd.read_csv(csv_path, dtype=str, comment="#", keep_default_na=False)
    assert list(csv.columns) == list(df.columns), "the columns differ"
    assert len(csv) == len(df), "rows: CLI %d, Python %d" % (len(csv), len(df))
    bad = 0
    for name in csv.columns:
        ours = list(map(fmt10, df[name].tolist()))
        theirs = csv[name].tolist()
        if ours == theirs:
            continue
        for i, (a, b) in enumerate(zip(ours, theirs)):
            if not same_text(a, b):
                bad += 1
                if bad < 5:
                    print("row %d %s: Python %s, CLI %s" % (i, name, a, b))
    assert bad == 0, "%d cells differ" % bad


def compare_metrics(m, json_path):
    with open(json_path) as f:
        want = json.load(f)
    for key in ("ess_K", "emax_K", "pavg_W", "t_reach_s", "E_in_J", "E_air_J", "E_out_J",
                "E_stored_J", "steps", "rhs_evals", "jac_evals", "events", "err_test_fails",
                "nonlin_fails", "reinits", "reversed"):
        if want[key] is None:
            assert not math.isfinite(m[key]), key
        else:
            assert m[key] == want[key], "%s: Python %r, CLI %r" % (key, m[key], want[key])
    assert set(m.units) == set(m)


def same_header(df, csv_path):
    """df.attrs["header"] is what read_csv gives for the CLI's CSV, the start
    time aside."""
    want = dict(ht.read_csv(csv_path).attrs["header"])
    got = dict(df.attrs["header"])
    assert want.pop("date") and got.pop("date")
    assert got == want


def check_run_equals_cli(name, cli, tmp_path, sets):
    path = scenario_path(name)
    csv, js = tmp_path / "r.csv", tmp_path / "m.json"
    args = [a for k, v in sets.items() for a in ("--set", "%s=%r" % (k, v))]
    run_cli(cli, "run", path, *args, "--out", str(csv), "--metrics-json", str(js), "-q")
    df = ht.Scenario(path, set=sets).run()
    assert df.attrs["units"]["T_engine_K"] == "K"
    assert df.attrs["units"]["p_load_fan_Pa"] == "Pa"
    compare_with_csv(df, csv)
    compare_metrics(df.attrs["metrics"], js)
    same_header(df, csv)


def test_header_equals_cli(cli, tmp_path):
    """The run's header in df.attrs["header"] is the CLI CSV's: the scenario
    file and its hash, the overlay, the sets, and the law designed apart
    (--design-params, --design-set: design=Scenario(...))."""
    path = scenario_path("test01.yaml")
    over, dover = tmp_path / "over.yaml", tmp_path / "dover.yaml"
    over.write_text("params:\n  C_engine_JK: 95000\n")
    dover.write_text("params:\n  C_engine_JK: 90000\n")
    csv = tmp_path / "r.csv"
    run_cli(cli, "run", path, "--params", str(over), "--set", "duration_s=2", "--set", "K_P=0.5",
            "--design-params", str(dover), "--design-set", "T_amb_K=300", "--out", str(csv), "-q")
    sc = ht.Scenario(path, params=str(over), set={"duration_s": 2, "K_P": 0.5})
    df = sc.run(design=ht.Scenario(path, params=str(dover), set={"T_amb_K": 300}))
    h = df.attrs["header"]
    assert h["overlay_path"] == str(over) and h["design_params_path"] == str(dover)
    assert h["sets"] == "duration_s=2 K_P=0.5" and h["design_sets"] == "T_amb_K=300"
    same_header(df, csv)


@pytest.mark.parametrize("name", ["test01.yaml", "test11.yaml"])
def test_run_equals_cli(name, cli, tmp_path):
    """Test 1 (servo valves) and Test 11 (poppet valves), 300 s: every cell
    of the DataFrame, printed by the CSV's rule, is the CLI's CSV cell, and the
    metrics are the CLI's metrics JSON's."""
    check_run_equals_cli(name, cli, tmp_path, {"duration_s": 300})


@pytest.mark.slow
@pytest.mark.parametrize("name", ["test01.yaml", "test11.yaml"])
def test_full_run_equals_cli(name, cli, tmp_path):
    """The same over the scenarios' whole 2000 s."""
    check_run_equals_cli(name, cli, tmp_path, {})


def test_overlay_and_sets_equal_cli(source, cli, tmp_path):
    """A parameter overlay and --set values as the CLI applies them."""
    path = scenario_path("test01.yaml")
    params = os.path.join(source, "examples", "calibrate", "bench_radiator_node.yaml")
    csv, js = tmp_path / "r.csv", tmp_path / "m.json"
    run_cli(cli, "run", path, "--params", params, "--set", "duration_s=200", "--set", "K_P=1.5",
            "--out", str(csv), "--metrics-json", str(js), "-q")
    sc = ht.Scenario(path, params=params).set(duration_s=200).set_arg("K_P=1.5")
    assert sc["K_P"] == 1.5
    df = sc.run()
    compare_with_csv(df, csv)
    compare_metrics(df.attrs["metrics"], js)


def test_array_is_the_frame():
    sc = ht.Scenario(scenario_path("test01.yaml"), set={"duration_s": 50})
    data, names, units = sc.run(array=True)
    df = sc.run()
    assert list(df.columns) == names
    assert np.array_equal(df.to_numpy(), data, equal_nan=True)
    assert data.shape == (5001, len(names))
    assert dict(zip(names, units)) == df.attrs["units"]


def test_branch_is_identical():
    """A copy at 300 s run to 600 s equals its source run to 600 s, and both
    equal one uninterrupted run.  At 300 s Test 1 is past its warm-up (about
    200 s): the PID's integral, the reached-reference time, the metrics'
    sums and the integrator's history are all live, so a copy that missed
    any of them would part from its source by 600 s, as at 1000 s of 2000."""
    sc = ht.Scenario(scenario_path("test01.yaml"))
    whole = sc.world().run(600)
    w = sc.world()
    first = w.run(300)
    b = w.copy()
    assert b.time == w.time == 300
    rest_a = w.run(600)
    rest_b = b.run(600)
    assert np.array_equal(rest_a.to_numpy(), rest_b.to_numpy(), equal_nan=True)
    joined = np.vstack([first.to_numpy(), rest_a.to_numpy()])
    assert np.array_equal(joined, whole.to_numpy(), equal_nan=True)
    assert w.metrics() == b.metrics()


@pytest.mark.parametrize("steady", [False, True])
def test_linearize_equals_cli(cli, tmp_path, steady):
    """numpy A, B, C, D are `hydrotherm linearize`'s (JSON prints each
    double in the fewest digits that read back as it)."""
    path = scenario_path("test01.yaml")
    out = tmp_path / "lin.json"
    if steady:
        run_cli(cli, "linearize", path, "--steady", "--set", "u_fan0_V=5", "--set", "u_pump0_V=5",
                "--out", str(out))
        sc = ht.Scenario(path).set(control=1, u_fan0_V=5, u_pump0_V=5)
        w = sc.world()
        w.run_to_rest(20000)
    else:
        run_cli(cli, "linearize", path, "--at-time", "500", "--inputs", "u_fan_V,u_pump_V,Q_in_W",
                "--outputs", "T_engine_K,fan_rpm", "--out", str(out))
        w = ht.Scenario(path).world()
        w.run(500, every=1 << 40)
    with open(out) as f:
        want = json.load(f)
    lin = w.linearize(*([] if steady else (["u_fan_V", "u_pump_V", "Q_in_W"],
                                           ["T_engine_K", "fan_rpm"])))
    for k in "ABCD":
        m = getattr(lin, k)
        ref = np.array(want[k], dtype=float).reshape(m.shape)
        assert np.array_equal(m, ref), k
    assert lin.states == [s["name"] for s in want["states"]]
    assert lin.inputs == [s["name"] for s in want["inputs"]]
    assert lin.outputs == [s["name"] for s in want["outputs"]]
    assert np.array_equal(lin.x0, [s["value"] for s in want["states"]])
    assert lin.t_s == want["operating_point"]["t_s"]


def test_errors_carry_the_library_message(cli):
    r = run_cli(cli, "run", "--set", "K_P=-5", "--out", "/dev/null", check=False)
    assert r.returncode == 2
    with pytest.raises(ht.Error) as e:
        ht.Scenario().set(K_P=-5)
    msg = str(e.value)
    assert e.value.code == "HT_EINVAL"
    assert msg and "\n" not in msg
    assert msg in r.stderr
    with pytest.raises(ht.Error) as e:
        ht.Scenario("no-such-file.yaml")
    assert "no-such-file.yaml" in str(e.value)
    assert e.value.code in ("HT_EFILE", "HT_EPARSE")
    with pytest.raises(ht.Error):
        ht.Scenario().world().signal("no_such_signal")


def test_scenario_pickles():
    import pickle
    sc = ht.Scenario(scenario_path("test01.yaml"), set={"duration_s": 30}).add_step("Q_in_W", 10, 8000)
    back = pickle.loads(pickle.dumps(sc))
    assert back.schedule("Q_in_W") == sc.schedule("Q_in_W")
    assert (8000.0 in [v for _, v in back.schedule("Q_in_W")])
    assert back["duration_s"] == 30


def test_scenario_built_in_python_equals_the_file(cli, tmp_path):
    """Test 5 built in Python (the defaults, its keys, its ram-air window as
    input steps) runs as the CLI runs examples/thesis/test05.yaml.  Both
    write every 10th of the 120 000 samples (the metrics are of them all):
    a scenario built otherwise parts from the file's at the first step, and
    at its metrics."""
    csv, js = tmp_path / "r.csv", tmp_path / "m.json"
    run_cli(cli, "run", scenario_path("test05.yaml"), "--set", "duration_s=1200", "--every", "10",
            "--out", str(csv), "--metrics-json", str(js), "-q")
    sc = ht.Scenario().set(duration_s=1200, T_engine0_K=304.5, T_radiator0_K=304.5,
                           T_ref_offset_K=322, T_ref_amplitude_K=0, Q_in_W=12000, v_ram_ms=0)
    sc.add_step("v_ram_ms", 600, 35 / 3.6).add_step("v_ram_ms", 1100, 0)
    df = sc.run(every=10)
    assert len(df) == 12001
    compare_with_csv(df, csv)
    compare_metrics(df.attrs["metrics"], js)


def test_design_apart_equals_cli(cli, tmp_path):
    """Design and plant apart: Test 1's LQI designed on the scenario file and
    run on a radiator 30 % less effective (design=Scenario(file) with the law
    named), as `run --set eps=0.483 --design-set controller=lqi` gives it, bit
    for bit; the world's path (World(design=...)) gives the same metrics, and
    the law designed on the run's own plant is another one."""
    path = scenario_path("test01.yaml")
    csv, js = tmp_path / "r.csv", tmp_path / "m.json"
    sets = {"duration_s": 300, "controller": 1, "eps": 0.483}
    run_cli(cli, "run", path, "--set", "duration_s=300", "--set", "controller=lqi", "--set", "eps=0.483",
            "--design-set", "controller=lqi", "--out", str(csv), "--metrics-json", str(js), "-q")
    run = ht.Scenario(path, set=sets)
    design = ht.Scenario(path, set={"controller": 1})
    df = run.run(design=design)
    compare_with_csv(df, csv)
    compare_metrics(df.attrs["metrics"], js)
    w = run.world(design=design)
    w.run(300)
    assert w.metrics()["ess_K"] == df.attrs["metrics"]["ess_K"]
    own = run.run()
    assert own.attrs["metrics"]["emax_K"] != df.attrs["metrics"]["emax_K"]
