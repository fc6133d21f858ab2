"""hydrotherm.plot draws the panels `hydrotherm plot` draws: the same panel
titles from one table (ht_plot_panel_at) for a servo run, a poppet run and a
bench log, a PNG of the gnuplot figure's size, the scenario's windows."""
import hashlib
import os
import re
import struct

import hydrotherm as ht
from conftest import run_cli, scenario_path


def _gp_titles(gp):
    with open(gp) as f:
        return re.findall(r"^set title '([^']*)'", f.read(), re.M)


def _png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


def test_same_panels_as_gnuplot(cli, tmp_path):
    for name, n in (("test01.yaml", 5), ("test11.yaml", 5)):
        csv, fig = tmp_path / ("%s.csv" % name), tmp_path / ("%s.png" % name)
        run_cli(cli, "run", scenario_path(name), "--set", "duration_s=40", "--out", str(csv),
                "--plot", str(fig), "-q")
        gnuplot = _gp_titles(str(fig)[:-4] + ".gp")
        df = ht.read_csv(csv)
        assert ht.panel_titles(df) == gnuplot
        assert len(gnuplot) == n
        sc = ht.Scenario(scenario_path(name), set={"duration_s": 40})
        out = tmp_path / ("%s.py.png" % name)
        f = ht.plot(df, out, scenario=sc)
        assert [a.get_title() for a in f.axes if a.get_title()] == gnuplot
        assert _png_size(out) == _png_size(fig) == (1300, 1500)
        # the poppet run draws duties: the valve panel's axis says so
        axis = [a.get_ylabel() for a in f.axes if a.get_title() == "Valve commands and heater power"]
        assert axis == (["Poppet duty [-]"] if name == "test11.yaml" else ["Valve command [V]"])
        # the title's lines: those of the gnuplot script
        with open(str(fig)[:-4] + ".gp") as g:
            labels = dict(re.findall(r"^set label (10[12]) '([^']*)'", g.read(), re.M))
        assert labels["102"] == "parameter set: thesis bench + --set duration_s=40"
        assert sorted(t.get_text() for t in f.texts) == sorted(labels.values())


def test_windows_and_bench_log(tmp_path):
    # a 0.1 s period: 7000 lock-step exchanges with the virtual bench instead
    # of 70 000 (a tenth of the CPU); the log, its header and its windows are
    # what this checks, not the law
    sc = ht.Scenario(scenario_path("test03.yaml"), set={"duration_s": 700, "period_s": 0.1})
    # the scenario's heat window (600-1100 s) ends at the run's end
    assert sc.config().plot_windows() == [(600.0, 700.0, "heat +4 kW")]
    with ht.VirtualBench(sc) as vb:
        r = ht.bench_run(sc, vb.uri, duration=700)
    log = r["log"]
    # its header names the recipe's scenario file, hash and sets (ht_run_meta)
    h = log.attrs["header"]
    path = scenario_path("test03.yaml")
    with open(path, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    assert (h["scenario"], h["scenario_path"], h["scenario file"]) == ("test03", path, path)
    assert h["scenario_sha256"] == sha and h["sets"] == "duration_s=700 period_s=0.1" and h["nsets"] == "2"
    assert h["parameter set"] == "thesis bench + --set duration_s=700 period_s=0.1"
    # the bench log has no power column: the same panels less the power
    titles = ht.panel_titles(log)
    assert titles == [p["title"] for p in ht._hydrotherm.plot_panels()][:4]
    # its heater window, from its Q_in_W column
    f = ht.plot(log, tmp_path / "log.png")
    assert _png_size(tmp_path / "log.png") == (1300, 1500)
    t_end = float(log["t_s"].iloc[-1])
    assert ht._hydrotherm.plot_windows_of("Q_in_W", log["t_s"], log["Q_in_W"]) == [
        (600.0, t_end, "heat +4 kW")]
    assert f.axes[0].texts[0].get_text().strip() == "heat +4 kW"
