"""hydrotherm: the hydraulically driven engine-cooling bench (Frick, Clemson 2007)
from Python, on the C library libhydrotherm.

    import hydrotherm as ht
    sc = ht.Scenario("examples/thesis/test01.yaml", set={"duration_s": 300})
    df = sc.run()                      # pandas DataFrame, df.attrs["units"]
    w = sc.world(); w.run(1000)        # a world you step, copy, linearize
    m = w.metrics()                    # dict, m.units the units

A control law written in Python is any object with

    period              its sample period, s (the world and the bench loop run it there)
    step(t, sensors)    -> an Actuators, a dict of some of its fields (u_fan_V,
                        u_pump_V, duty_fan, duty_pump, Q_heater_W, poppet; the
                        others are held) or None (all held); sensors is a
                        Sensors (T_engine_K, fan_rpm, ..., sensor_units)
    reference(t)        optional: the temperature it holds T_engine to (T_ref_K,
                        the error metrics)
    state_size, reset(x), step(t, sensors, x)
                        optional: state the runner keeps (a numpy view), so that
                        World.copy carries it; state in the object's attributes
                        is not copied

handed to Scenario.run/world(controller=...) or bench_run(controller=...).  It
runs with the GIL taken once per period: about 1.5 us a period through the
library's controller ops (controller_cost; bench/python_run.sh), about 1 us
more CPU per period than the built-in PID in Test 1's run.  An exception in it
stops the run and is raised to the caller.

A Scenario is a recipe (a YAML file, parameter overlays, key=value sets, input
steps) replayed on the library's configuration whenever a world is built, so
it can be pickled to worker processes (sweep, run_many).  Errors of the
library raise hydrotherm.Error with its one-line message; Ctrl-C stops a run
(KeyboardInterrupt).
"""
import concurrent.futures
import io
import itertools
import json
import os
import socket
import time

import numpy as np

from . import _hydrotherm as _c
from ._hydrotherm import Actuators, Error, Sensors
from .figure import _params_of, header_of, panel_titles, plot, read_csv

__version__ = _c.version
sensor_units = dict(_c.sensor_units)

__all__ = [
    "Scenario", "World", "Error", "Sensors", "Actuators", "Metrics", "Linear", "keys",
    "sweep", "run_many", "calibrate", "lag", "lag_defaults", "lag_sweep", "VirtualBench", "bench_run",
    "controller_cost", "METRIC_UNITS", "sensor_units", "plot", "read_csv", "panel_titles",
]

# The units of the run's metrics and solver counts: the library's one list
# (HT_RUN_METRICS and HT_RUN_COUNTS, hydrotherm_run.h), as the metrics JSON.
METRIC_UNITS = {name: unit for name, unit, _doc in _c.metric_table}


class Metrics(dict):
    """A run's metrics (Table 4.3 and the solver counts): a dict of values;
    .units gives each one's unit."""

    def __init__(self, values):
        super().__init__(values)
        self.units = {k: METRIC_UNITS.get(k, "-") for k in self}


def keys():
    """The configuration keys (name, unit, default, min, max, source, doc) as a
    pandas DataFrame indexed by name."""
    import pandas as pd
    return pd.DataFrame(_c.keys()).set_index("name")


def _frame(data, names, units, name=None, res=None):
    import pandas as pd
    df = pd.DataFrame(data, columns=names, copy=False)
    df.attrs["units"] = dict(zip(names, units))
    if name is not None:
        df.attrs["scenario"] = name
    if res is not None and res.get("header"):
        # the run's header, as read_csv reads a results CSV's '#' lines
        df.attrs["header"] = header_of(res["header"].splitlines())
    return df


def _number(v):
    """A value as --set writes it: the shortest text that reads back the same."""
    t = repr(float(v))
    return t[:-2] if t.endswith(".0") else t


class Scenario:
    """A scenario: the built-in defaults (thesis Test 1), a YAML file, parameter
    overlays and key=value sets, applied in order.

        Scenario()                                   the built-in Test 1
        Scenario("test11.yaml", params="fit.yaml", set={"duration_s": 300})
    """

    def __init__(self, path=None, params=None, set=None):
        self._ops = []
        if path is not None:
            self._ops.append(("yaml", os.fspath(path)))
        for p in ([params] if isinstance(params, (str, os.PathLike)) else params or []):
            self._ops.append(("params", os.fspath(p)))
        if set:
            self.set(**set) if isinstance(set, dict) else [self.set_arg(a) for a in set]
        self._config = None
        self.config()  # errors now, not at the first run

    # -- the recipe
    def _add(self, op):
        self._ops.append(op)
        self._config = None
        try:
            self.config()
        except Error:
            self._ops.pop()
            self._config = None
            raise
        return self

    def set(self, **values):
        """Sets keys (ht_config_set): sc.set(duration_s=300, K_P=2).  Returns self."""
        for k, v in values.items():
            self._add(("set", k, float(v)))
        return self

    def set_arg(self, arg):
        """Applies "key=value" as `--set` does.  Returns self."""
        return self._add(("arg", str(arg)))

    def load_params(self, path):
        """Loads a parameter overlay (params: {key: value}).  Returns self."""
        return self._add(("params", os.fspath(path)))

    def add_step(self, input, t_s, value):
        """Adds a step of an input schedule (Q_in_W, v_ram_ms, T_amb_K, u_fan_V,
        u_pump_V).  Returns self."""
        return self._add(("step", input, float(t_s), float(value)))

    def __setitem__(self, key, value):
        self.set(**{key: value})

    def __getitem__(self, key):
        return self.config().get(key)

    def _meta_inputs(self, kind=None, design=None):
        """What the outputs' header says of this recipe (ht_run_meta_inputs):
        (kind, scenario file, overlay, sets, design overlay, design sets).
        The last scenario file and overlay of the recipe are named (the
        header holds one of each); set(), set_arg() and add_step() are its
        sets, in order, as --set writes them (a step as INPUT@T_S=VALUE)."""
        def files_sets(ops):
            yaml = params = None
            sets = []
            for op in ops:
                if op[0] == "yaml":
                    yaml = op[1]
                elif op[0] == "params":
                    params = op[1]
                elif op[0] == "set":
                    sets.append("%s=%s" % (op[1], _number(op[2])))
                elif op[0] == "arg":
                    sets.append(op[1])
                elif op[0] == "step":
                    sets.append("%s@%s=%s" % (op[1], _number(op[2]), _number(op[3])))
            return yaml, params, sets
        yaml, params, sets = files_sets(self._ops)
        dparams, dsets = None, []
        if design is not None:
            # the design scenario's own overlay and sets (its file is this one's)
            _, dparams, dsets = files_sets(design._ops)
        return (kind, yaml, params, sets, dparams, dsets)

    def copy(self):
        s = Scenario.__new__(Scenario)
        s._ops = list(self._ops)
        s._config = None
        return s

    def with_(self, **values):
        """A copy with keys set."""
        return self.copy().set(**values)

    def __getstate__(self):
        return {"ops": self._ops}

    def __setstate__(self, st):
        self._ops = st["ops"]
        self._config = None

    def config(self):
        """The library's configuration (built from the recipe once)."""
        if self._config is None:
            c = _c.Config()
            for op in self._ops:
                if op[0] == "yaml":
                    c.load_yaml(op[1])
                elif op[0] == "params":
                    c.load_params(op[1])
                elif op[0] == "set":
                    c.set(op[1], op[2])
                elif op[0] == "arg":
                    c.set_arg(op[1])
                elif op[0] == "step":
                    c.add_step(op[1], op[2], op[3])
            self._config = c
        return self._config

    @property
    def name(self):
        return self.config().name()

    def schedule(self, input):
        """An input's step schedule as a list of (t_s, value)."""
        return self.config().schedule(input)

    def world(self, controller=None, integrator=None, design=None):
        """The scenario's world, built and initialized at t = 0 (the law the
        scenario names, or `controller`: an object with period and step).
        design: a Scenario the model-based law is designed on (its plant, the
        law's own keys staying this one's), as --design-params/--design-set."""
        return World(self, controller=controller, integrator=integrator, design=design)

    def run(self, duration=None, every=1, controller=None, integrator=None, array=False, design=None):
        """Runs the scenario to duration (default duration_s): a DataFrame
        (df.attrs["units"], df.attrs["metrics"]), or with array=True the
        tuple (rows x columns array, names, units).  design: as world()."""
        dc = design.config() if design is not None else None
        if controller is None and duration is None:
            # the library's run of a scenario, as `hydrotherm run` makes it
            data, names, units, res = _c.run_config(self.config(), every, integrator or "", dc,
                                                    self._meta_inputs(design=design))
            if array:
                return data, names, units
            out = _frame(data, names, units, self.name, res)
            out.attrs["metrics"] = Metrics(res.get("metrics", {}))
            return out
        w = self.world(controller=controller, integrator=integrator, design=design)
        out = w.run(duration, every=every, array=array)
        if not array:
            out.attrs["metrics"] = w.metrics()
        return out

    def __repr__(self):
        return "Scenario(%s)" % ", ".join(repr(o) for o in self._ops)


class Linear:
    """The linear model dx/dt = A x + B u, y = C x + D u at an operating point
    (deviations): numpy A, B, C, D and the names and units of states, inputs
    and outputs, the operating point x0, u0, y0 and the eigenvalues."""

    def __init__(self, d):
        self.__dict__.update(d)
        self.eigenvalues = np.asarray(d["eig_re"]) + 1j * np.asarray(d["eig_im"])

    def __repr__(self):
        return "Linear(nx=%d, nu=%d, ny=%d, t_s=%g)" % (
            self.A.shape[0], self.B.shape[1], self.C.shape[0], self.t_s)


class World:
    """A scenario's world at its current time: run it on, copy it (a branch),
    read its signals and metrics, linearize it."""

    def __init__(self, scenario=None, controller=None, integrator=None, _w=None, design=None):
        if _w is not None:
            self._w = _w
            self._meta = None
            return
        scenario = scenario if scenario is not None else Scenario()
        dc = design.config() if design is not None else None
        self._w = _c.World(scenario.config(), controller, integrator or "", dc)
        self._meta = scenario._meta_inputs(design=design)

    @property
    def time(self):
        return self._w.time

    @property
    def name(self):
        return self._w.name

    @property
    def duration_s(self):
        return self._w.duration_s

    @property
    def signals(self):
        """The signals as a list of (name, unit)."""
        return list(zip(self._w.signal_names(), self._w.signal_units()))

    def signal(self, name):
        return self._w.signal(name)

    def run(self, t_end=None, every=1, array=False):
        """Runs from the current time to t_end (default the scenario's
        duration_s).  Rows: every `every`-th controller sample (t = 0 once),
        and the end state when it is not the last row.  A DataFrame with
        attrs["units"], or with array=True (array, names, units)."""
        t_end = self._w.duration_s if t_end is None else float(t_end)
        data, names, units, res = self._w.run(t_end, every, self._meta)
        if array:
            return data, names, units
        return _frame(data, names, units, self._w.name, res)

    def metrics(self):
        """Metrics of the run so far and the solver counts: a Metrics dict."""
        d = dict(self._w.metrics())
        d.update(self._w.stats())
        return Metrics(d)

    def copy(self):
        """A world on the same model with this one's run data (ht_world_copy):
        it goes on exactly as this one would."""
        w = World(_w=self._w.copy())
        w._meta = self._meta
        return w

    def run_to_rest(self, t_max=3000.0):
        """Runs until the plant is at rest (ht_world_run_to_rest); the time."""
        return self._w.run_to_rest(t_max)

    def linearize(self, inputs=None, outputs=None):
        """The linear model at the current state (ht_linearize)."""
        return Linear(self._w.linearize(list(inputs or []), list(outputs or [])))


# ---------------------------------------------------------------- many runs
def _run_metrics(scenario, values):
    sc = scenario.with_(**values) if values else scenario
    w = sc.world()
    w.run(every=1 << 62)
    return w.metrics()


def run_many(scenarios, jobs=None, mp_context=None):
    """Runs scenarios on a process pool (each worker builds its own world);
    the list of their Metrics in order."""
    jobs = jobs or _c.default_jobs()
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs, mp_context=mp_context) as ex:
        return list(ex.map(_run_metrics, scenarios, [None] * len(scenarios)))


def sweep(scenario, jobs=None, mp_context=None, **grid):
    """Runs scenario once per value of a key (sweep(sc, K_P=[1, 2, 3])) or per
    combination of several keys' values, on a process pool; a DataFrame of the
    keys' values and each run's metrics (attrs["units"])."""
    import itertools
    import pandas as pd
    names = list(grid)
    points = [dict(zip(names, combo)) for combo in itertools.product(*grid.values())]
    jobs = jobs or _c.default_jobs()
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs, mp_context=mp_context) as ex:
        results = list(ex.map(_run_metrics, [scenario] * len(points), points))
    df = pd.DataFrame([{**p, **m} for p, m in zip(points, results)])
    table = keys()
    units = {k: table.loc[k, "unit"] for k in names}
    units.update(METRIC_UNITS)
    df.attrs["units"] = units
    return df


# ---------------------------------------------------------------- studies
def lag_defaults():
    """The lag study's defaults, the library's (ht_lag_options_default): a dict
    offset_V, amp_V, freq_Hz, t_max_s."""
    return _c.lag_defaults()


def lag(actuator="fan", offset_V=None, amp_V=None, freq_Hz=None, t_max_s=None, base=None):
    """The lag of the rotor speed behind a sine command (Figure 3.6,
    ht_lag_run): a dict lag_s, phase_deg, amplitude_rpm, mean_rpm, ...
    A value not given is the library's default (lag_defaults())."""
    return _c.lag_run(_pump(actuator), offset_V, amp_V, freq_Hz, t_max_s,
                      base.config() if base is not None else None)


def lag_sweep(actuator="fan", what="J", values=None, offset_V=None, amp_V=None, freq_Hz=None,
              t_max_s=None, base=None, jobs=None):
    """The lag over the actuator's inertia (what="J", kg m^2) or the
    frequency (what="f", Hz) (ht_lag_sweep, on threads): a DataFrame."""
    import pandas as pd
    pts = _c.lag_sweep(_pump(actuator), what, list(values or []), offset_V, amp_V, freq_Hz,
                       t_max_s, base.config() if base is not None else None,
                       jobs or _c.default_jobs())
    df = pd.DataFrame(pts)
    df.attrs["units"] = {"value": "kg m^2" if what == "J" else "Hz", "lag_s": "s",
                         "phase_deg": "deg", "amplitude_rpm": "rpm", "mean_rpm": "rpm",
                         "t_end_s": "s"}
    return df


def _pump(actuator):
    if actuator not in ("fan", "pump"):
        raise ValueError("actuator: expected 'fan' or 'pump'")
    return actuator == "pump"


class CalibResult:
    """A fit (ht_calib_fit): params and residuals DataFrames, summary,
    status, report (the JSON report as a dict), overlay (its text: a
    parameter overlay Scenario.load_params takes) and the compared time
    series (series: name -> DataFrame t_s, NAME_measured, _initial, _fitted)."""

    def __init__(self, c):
        import pandas as pd
        self.status = c.status()
        self.params = pd.DataFrame(c.params()).set_index("name")
        self.residuals = pd.DataFrame(c.residuals())
        self.summary = dict(c.summary())
        self.report = json.loads(c.report())
        self.overlay = c.overlay()
        self.series = {n: pd.read_csv(io.StringIO(c.series_csv(k)), comment="#")
                       for k, n in enumerate(c.series_names())}

    def write_overlay(self, path):
        with open(path, "w") as f:
            f.write(self.overlay)
        return path


def calibrate(targets, jobs=None, max_iter=None, progress=None):
    """Fits the parameters of a targets file (docs/calibrate.md) to its
    measurements; progress(iteration, cost) after each iteration."""
    c = _c.Calib(os.fspath(targets))
    c.fit(jobs or 0, max_iter or 0, progress)
    return CalibResult(c)


# ---------------------------------------------------------------- bench
def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class VirtualBench:
    """The virtual bench (the scenario's plant behind the Modbus register
    map) served on a loopback port from a thread:

        with ht.VirtualBench(sc) as vb:
            r = ht.bench_run(sc, vb.uri, controller=MyLaw(), duration=10)
    """

    def __init__(self, scenario=None, lockstep=True, port=None, t_end=0.0):
        self.scenario = scenario if scenario is not None else Scenario()
        self.port = port or _free_port()
        self.uri = "modbus-tcp://127.0.0.1:%d" % self.port
        self._vb = _c.VirtualBench(self.scenario.config(), self.port, lockstep, t_end)
        deadline = time.monotonic() + 10.0
        while True:
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=0.5).close()
                break
            except OSError:
                if time.monotonic() > deadline:
                    self.stop()
                    raise Error("the virtual bench did not listen on port %d" % self.port)
                time.sleep(0.02)

    def stop(self):
        self._vb.stop()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def bench_run(scenario, uri, controller=None, duration=None, lockstep=True):
    """Runs a controller (a Python law, or None: the scenario's) against a
    bench (ht_bench_run): a dict end, periods, overruns, fault, ... and log
    (the bench log as a DataFrame)."""
    import pandas as pd
    r = dict(_c.bench_run(scenario.config(), uri, controller, float(duration or 0.0), lockstep,
                          scenario._meta_inputs("bench log"), _params_of(scenario)))
    if r["log"]:
        text = r["log"]
        head = itertools.takewhile(lambda line: line.startswith("#"), text.splitlines())
        r["log"] = pd.read_csv(io.StringIO(text), comment="#")
        r["log"].attrs["header"] = header_of(head)
    else:
        r["log"] = None
    return r


def controller_cost(controller, n=10000):
    """The cost of one period of a Python law called through the library's
    controller ops (GIL taken, sensors handed over, commands read back and
    clamped): a dict calls, seconds, per_call_s."""
    return dict(_c.law_cost(controller, n))
