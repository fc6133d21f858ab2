"""The figure of a run with matplotlib: the panels `hydrotherm plot` draws
through gnuplot, from the library's one panel table (ht_plot_panel_at,
_hydrotherm.plot_panels) and by its rules (hydrotherm_results.h): a trace is
drawn when its columns are there, a panel's alt traces (poppet duties) stand
in for its other left-axis traces when one of their columns is nonzero, a
panel with nothing to draw is left out, the ranges leave the legend a strip
free of data, the disturbance windows are shaded across every panel."""
import math
import re

import numpy as np

from . import _hydrotherm as _c

_WINDOW_COLOR = "#f3c87a"


def header_of(lines):
    """The '# key: value' pairs of a results CSV's or bench log's '#' lines
    (an iterable of lines; the first pair of a key wins)."""
    header = {}
    for line in lines:
        key, sep, value = line[1:].strip().partition(": ")
        if sep and key:
            header.setdefault(key, value.strip())
    return header


def read_csv(path):
    """A results CSV or a bench log as a DataFrame: the '#' lines before the
    column header are skipped and their '# key: value' pairs put in
    df.attrs["header"] (scenario, parameter set, ...); '#' lines after it are
    skipped too."""
    import pandas as pd
    lines = []
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if not line.startswith("#"):
                break
            lines.append(line)
    df = pd.read_csv(path, skiprows=len(lines), comment="#")
    df.attrs["header"] = header_of(lines)
    return df


def _mathtext(label):
    """gnuplot's enhanced text (X_{ab}, X_a) as matplotlib's mathtext."""
    label = re.sub(r"([A-Za-z])_\{([^}]*)\}", r"$\1_{\2}$", label)
    return re.sub(r"(?<![$\w])([A-Za-z])_([A-Za-z0-9])(?![\w{])", r"$\1_\2$", label)


def _params_of(scenario):
    """What a Scenario recipe's parameters are, as `hydrotherm run` says it."""
    text = "thesis bench"
    sets = []
    for op in scenario._ops:
        if op[0] == "params":
            text += " + --params " + op[1]
        elif op[0] == "set":
            sets.append("%s=%g" % (op[1], op[2]))
        elif op[0] == "arg":
            sets.append(op[1])
    if sets:
        text += " + --set " + " ".join(sets)
    return text


class _Columns:
    """The facts the rules need about a DataFrame's columns."""

    def __init__(self, df):
        self.df = df
        self.names = set(df.columns)

    def has(self, name):
        return name is not None and name in self.names

    def values(self, name, scale=1.0):
        return self.df[name].to_numpy(dtype=float) * scale

    def nonzero(self, name):
        v = self.values(name)
        return bool(np.any(np.isfinite(v) & (v != 0.0)))


def _trace_ok(c, t, ess):
    if t["kind"] == "fill":
        return c.has(t["column"]) and c.has(t["column_b"])
    if t["kind"] == "ess":
        return not math.isnan(ess) and (t["column"] is None or c.has(t["column"]))
    if t["kind"] == "line":
        return c.has(t["column"]) or (c.has(t["column_a"]) and c.has(t["column_b"]))
    return c.has(t["column"])


def _line_values(c, t):
    if c.has(t["column"]):
        return c.values(t["column"], t["scale"])
    return c.values(t["column_a"], t["scale"]) - c.values(t["column_b"], t["scale"])


def panel_titles(df):
    """The titles of the panels plot(df) draws, in order."""
    return [p["title"] for p, _ in _panels(_Columns(df), _error_stats(_Columns(df))[0])]


def _error_stats(c):
    t = c.values("t_s")
    if c.has("e_K"):
        e = c.values("e_K")
    elif c.has("T_engine_K") and c.has("T_ref_K"):
        e = c.values("T_engine_K") - c.values("T_ref_K")
    else:
        return float("nan"), float("nan")
    return _c.plot_error_stats(t, e)


def _panels(c, ess):
    out = []
    for p in _c.plot_panels():
        alt = any(t["alt"] and c.has(t["column"]) and c.nonzero(t["column"]) for t in p["traces"])
        drawn = [t for t in p["traces"] if _trace_ok(c, t, ess) and (t["right"] or t["alt"] == alt)]
        if drawn:
            out.append((dict(p, alt=alt), drawn))
    return out


def _side_range(c, traces, right, ess):
    lo, hi = math.inf, -math.inf
    for t in traces:
        if t["right"] != right:
            continue
        pad = ess if t["kind"] == "ess" else 0.0
        cols = [t["column"]] + ([t["column_b"]] if t["kind"] == "fill" else [])
        for name in cols:
            if name is None and t["kind"] == "ess":
                a = b = 0.0
            elif c.has(name):
                v = c.values(name, t["scale"])
                v = v[np.isfinite(v)]
                if v.size == 0:
                    continue
                a, b = float(v.min()), float(v.max())
            else:
                continue
            lo, hi = min(lo, a - pad), max(hi, b + pad)
    return (lo, hi) if lo <= hi else (math.nan, math.nan)


def _windows_of_columns(c):
    t = c.values("t_s")
    out = []
    for name in _c.plot_window_inputs:
        if c.has(name):
            out += _c.plot_windows_of(name, t, c.values(name))
    return out


def plot(df, path=None, scenario=None, title=None, params=None, windows=None, dpi=100):
    """Draws a run's figure from a results DataFrame (Scenario.run), a results
    CSV or a bench log (read_csv, or a path): the panels of `hydrotherm plot`.

    scenario: the Scenario it was run from (its name, description and
    disturbance windows); title, params: the title's two lines (default: the
    file's '# scenario:' / '# parameter set:' header, else the scenario's);
    windows: [(t_on_s, t_off_s, label)] to shade (default: the scenario's
    schedule, else where the Q_in_W / v_ram_ms / T_amb_K columns leave their
    first value).  Writes path (.png, .svg, .pdf) when given; returns the
    matplotlib Figure."""
    from matplotlib.figure import Figure
    from matplotlib.transforms import blended_transform_factory

    if not hasattr(df, "columns"):
        df = read_csv(df)
    c = _Columns(df)
    if not (c.has("t_s") and c.has("T_engine_K")):
        raise ValueError("plot: expected columns t_s and T_engine_K (a results CSV or bench log)")
    header = df.attrs.get("header", {})
    ess, emax = _error_stats(c)
    if title is None:
        if "scenario" in header:
            title = header["scenario"]
            desc = header.get("description") or (scenario.config().description() if scenario else "")
        elif scenario is not None:
            title, desc = scenario.name, scenario.config().description()
        else:
            title, desc = df.attrs.get("scenario", "results"), ""
        if desc:
            title += ": " + desc
    if params is None:
        if "parameter set" in header:
            params = header["parameter set"]
        elif "params" in header:
            params = header["params"]
        elif "overlay" in header or "set" in header:
            params = " + ".join(x for x in ("--params " + header["overlay"] if "overlay" in header else "",
                                            header.get("set", "")) if x)
        elif scenario is not None:
            params = _params_of(scenario)
    if windows is None:
        windows = scenario.config().plot_windows() if scenario is not None else _windows_of_columns(c)

    panels = _panels(c, ess)
    t = c.values("t_s")
    every = -(-len(t) // 60000) if len(t) > 60000 else 1
    sl = slice(None, None, every)
    ranges = _c.plot_ranges
    fig = Figure(figsize=(13, 15), dpi=dpi)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    fig.subplots_adjust(left=0.075, right=0.925, top=0.92, bottom=0.045, hspace=0.35)
    fig.suptitle(title, fontsize=13, y=0.988)
    if params:
        fig.text(0.5, 0.962, "parameter set: " + params, ha="center", fontsize=10)
    for q, (ax, (p, traces)) in enumerate(zip(axes, panels)):
        ax.set_title(p["title"], fontsize=11)
        ax.set_ylabel(_mathtext(p["ylabel_alt"] if p["alt"] and p["ylabel_alt"] else p["ylabel"]))
        ax.grid(True, ls=":", alpha=0.6)
        ax.tick_params(labelbottom=True)
        right = None
        if p["y2label"] and not p["y2_celsius"]:
            right = ax.twinx()
            right.set_ylabel(_mathtext(p["y2label"]))
        handles = []
        for tr in traces:
            target = right if tr["right"] and right is not None else ax
            label = _mathtext(tr["label"])
            ls = "--" if tr["dashed"] else "-"
            if tr["kind"] == "fill":
                h = target.fill_between(t[sl], c.values(tr["column"], tr["scale"])[sl],
                                        c.values(tr["column_b"], tr["scale"])[sl],
                                        color=tr["color"], alpha=0.45, lw=0, label=label)
            elif tr["kind"] == "ess":
                mid = c.values(tr["column"], tr["scale"])[sl] if tr["column"] else np.zeros_like(t[sl])
                h = target.fill_between(t[sl], mid - ess, mid + ess, color=tr["color"], alpha=0.6,
                                        lw=0, label="%s = %.3g K" % (label, ess))
            elif tr["kind"] == "mean":
                v = c.values(tr["column"], tr["scale"])[sl]
                h, = target.plot(t[sl], np.cumsum(v) / np.arange(1, len(v) + 1), color=tr["color"],
                                 lw=tr["width"] * 0.75, ls=ls, label=label)
            else:
                h, = target.plot(t[sl], _line_values(c, tr)[sl], color=tr["color"],
                                 lw=tr["width"] * 0.75, ls=ls, label=label)
            handles.append(h)
        if p["y_error"]:
            ax.axhline(0.0, color="black", lw=0.5)
        # the ranges: a strip free of data for the legend
        lo, hi = _side_range(c, traces, False, ess)
        if p["y_from_zero"]:
            if hi > 0:
                ax.set_ylim(0, ranges["from_zero_top"] * hi)
        elif p["y_error"] and not math.isnan(emax):
            m = max(emax, ess if not math.isnan(ess) else 0.0, 0.1)
            ax.set_ylim(-(1 + ranges["strip_below"]) * m, (1 + ranges["strip_above"]) * m)
        elif hi > lo:
            ax.set_ylim(lo - ranges["strip_below"] * (hi - lo), hi + ranges["strip_above"] * (hi - lo))
        if right is not None:
            _, hi2 = _side_range(c, traces, True, ess)
            if hi2 > 0:
                right.set_ylim(0, ranges["from_zero_top"] * hi2)
        if p["y2_celsius"]:
            sec = ax.secondary_yaxis("right", functions=(lambda k: k - 273.15, lambda d: d + 273.15))
            sec.set_ylabel(p["y2label"])
        for t_on, t_off, wl in windows:
            ax.axvspan(t_on, t_off, color=_WINDOW_COLOR, alpha=0.35, lw=0, zorder=0)
            if q == 0:
                ax.text(t_on, 0.94, " " + wl, fontsize=9, va="top",
                        transform=blended_transform_factory(ax.transData, ax.transAxes))
        ax.legend(handles=handles, loc="upper right" if p["y_from_zero"] else "lower right",
                  ncol=len(handles), fontsize=9, framealpha=1.0, edgecolor="black")
    axes[-1].set_xlabel("Time [s]")
    axes[-1].set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1)
    if path is not None:
        fig.savefig(path)
    return fig
