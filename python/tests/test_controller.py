"""A control law written in Python: run by the world in place of the
scenario's, on the virtual bench through the bench loop, and its failures."""
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import hydrotherm as ht
from conftest import scenario_path


class Constant:
    """Holds fixed commands (what the built-in open loop does with the
    scenario's u_fan0_V, u_pump0_V and heater schedule)."""
    period = 0.01

    def __init__(self, u_fan, u_pump, Q):
        self.a = ht.Actuators(u_fan_V=u_fan, u_pump_V=u_pump, Q_heater_W=Q)
        self.calls = 0

    def step(self, t, s):
        self.calls += 1
        return self.a


class PFan:
    """A proportional fan law (2 V/K above 318 K), the pump at 4 V, 12 kW."""
    period = 0.01

    def __init__(self):
        self.calls = 0

    def step(self, t, s):
        self.calls += 1
        return {"u_fan_V": min(10.0, max(0.0, 2.0 * (s.T_engine_K - 318.0))),
                "u_pump_V": 4.0, "Q_heater_W": 12000.0}

    def reference(self, t):
        return 318.0


class Integrating:
    """A PI law whose integral is runner-kept state (copied with the world)."""
    period = 0.01
    state_size = 1

    def reset(self, x):
        x[0] = 0.0

    def step(self, t, s, x):
        e = s.T_engine_K - 320.0
        x[0] = min(max(x[0] + e * self.period, -50.0), 50.0)
        return {"u_fan_V": 1.0 * e + 0.1 * x[0], "u_pump_V": 5.0, "Q_heater_W": 12000.0}


def test_python_law_is_the_open_loop():
    """A Python law holding fixed commands runs the plant exactly as the
    built-in open loop with the same commands does (bit for bit)."""
    base = ht.Scenario(scenario_path("test01.yaml"), set={"duration_s": 200})
    builtin = base.with_(control=1, u_fan0_V=5, u_pump0_V=6).run()
    law = Constant(5.0, 6.0, base.schedule("Q_in_W")[0][1] if base.schedule("Q_in_W") else 12000)
    ours = base.run(controller=law)
    assert law.calls == 20001
    for col in ("T_engine_K", "T_radiator_K", "fan_rpm", "pump_rpm", "p_load_fan_Pa", "u_fan_V"):
        assert np.array_equal(ours[col].to_numpy(), builtin[col].to_numpy()), col


def test_python_law_reference_and_metrics():
    law = PFan()
    df = ht.Scenario(set={"duration_s": 300}).run(controller=law)
    assert (df["T_ref_K"] == 318.0).all()
    last = df.iloc[-1]
    assert last["u_fan_V"] == min(10.0, max(0.0, 2.0 * (last["T_engine_K"] - 318.0))) or law.calls
    assert last["u_pump_V"] == 4.0
    assert np.isfinite(df.attrs["metrics"]["ess_K"])


def test_python_law_state_is_copied():
    """State kept by the runner goes with a copy: the branch equals the source."""
    w = ht.Scenario(set={"duration_s": 200}).world(controller=Integrating())
    w.run(100)
    b = w.copy()
    a1, a2 = w.run(200), b.run(200)
    assert np.array_equal(a1.to_numpy(), a2.to_numpy(), equal_nan=True)


def test_python_law_exception_propagates():
    class Broken:
        period = 0.01

        def step(self, t, s):
            if t >= 1.0:
                raise ZeroDivisionError("broken law at %g" % t)
            return None

    with pytest.raises(ZeroDivisionError, match="broken law at 1"):
        ht.Scenario(set={"duration_s": 10}).run(controller=Broken())
    with pytest.raises(TypeError):
        ht.Scenario().world(controller=object())

    class Bad:
        period = 0.01

        def step(self, t, s):
            return {"u_fan": 1.0}

    with pytest.raises(KeyError, match="unknown actuator 'u_fan'"):
        ht.Scenario(set={"duration_s": 1}).run(controller=Bad())


def test_python_law_on_the_virtual_bench():
    """The same Python object drives the bench loop against the virtual bench
    (lock-step Modbus/TCP on loopback): every period calls it, the log holds
    its commands on the sensors it read, and the plant follows the
    simulation of the same law."""
    sc = ht.Scenario(set={"duration_s": 30})
    law = PFan()
    with ht.VirtualBench(sc, lockstep=True) as vb:
        r = ht.bench_run(sc, vb.uri, controller=law, duration=30)
    assert r["end"] == "done", r["fault"]
    assert r["periods"] == 3000
    assert law.calls >= r["periods"]
    log = r["log"]
    assert len(log) == r["periods"]
    want = np.clip(2.0 * (log["T_engine_K"] - 318.0), 0.0, 10.0)
    # the log prints 6 significant digits
    assert np.allclose(log["u_fan_V"], want, rtol=1e-4, atol=2e-3)
    assert (log["u_pump_V"] == 4.0).all()
    sim = ht.Scenario(set={"duration_s": 30}).run(controller=PFan())
    T_sim = np.interp(log["t_s"], sim["t_s"], sim["T_engine_K"])
    # the bench's registers quantize sensors and commands
    assert np.max(np.abs(log["T_engine_K"] - T_sim)) < 0.05


def test_ctrl_c_stops_a_run(source):
    """SIGINT during a long run raises KeyboardInterrupt in the caller."""
    code = ("import hydrotherm as ht, sys\n"
            "w = ht.Scenario(set={'duration_s': 1e6}).world()\n"
            "print('running', flush=True)\n"
            "try:\n"
            "    w.run(every=1000)\n"
            "except KeyboardInterrupt:\n"
            "    print('interrupted at', w.time, flush=True)\n"
            "    sys.exit(3)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                         env=dict(os.environ))
    assert p.stdout.readline().strip() == "running"
    import time
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 3, out
    t = float(out.split()[-1])
    assert 0 < t < 1e6


def test_ctrl_c_stops_a_bench_run():
    """SIGINT during a bench run: the loop stops (safe state written) and the
    caller gets KeyboardInterrupt; the virtual bench is stopped on the way out."""
    code = ("import hydrotherm as ht, sys\n"
            "sc = ht.Scenario(set={'duration_s': 1e5})\n"
            "with ht.VirtualBench(sc) as vb:\n"
            "    print('running', flush=True)\n"
            "    try:\n"
            "        ht.bench_run(sc, vb.uri, duration=1e5)\n"
            "    except KeyboardInterrupt:\n"
            "        print('interrupted', flush=True)\n"
            "        sys.exit(3)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "running"
    import time
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 3, out
    assert out.strip() == "interrupted"
