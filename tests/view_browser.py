"""view_browser.py -- the bench console (bench --view) in headless Chromium.

Run by tests/cli_view.sh.  Everything listens on 127.0.0.1, on ports free
when chosen (chosen again when another program takes one before the bind);
every wait is bounded, and a run is waited for as long as its log grows (a
loaded machine makes it slow, not wrong); every virtual bench runs with
--once and must end by itself, status 0, once its bench has gone; every
process started is killed at the end; a failure prints what the programs
said.
  (a) a lock-step virtual bench whose engine thermocouple opens at 450 s and
      bench --view over 600 s: the page loads; after the run the charts' last
      values (window.htView.last, canvas data-last) are the bench log's last
      row (or the one before: one sample); the fault and sensor indicators
      are on; the first faulted sample the page has is within one second
      (the history's spacing) of the log's fault; a reload shows the history
      again with the same last values;
  (b) bench --view --view-control: POSTs without the token, with a wrong one,
      with the token but a foreign Origin or Host are refused (403) and do
      not trip the bench; a GET of the action is refused (405); the page's
      safe-state button with the token trips the bench (the log's fault line
      names the operator) and the fault indicator turns on; a long URL is
      refused (414); the watchdog reset with the token is written and
      logged without a fault; a read-only view refuses the action (403);
  (c) six clients that ask for /events and never read do not grow the
      bench's memory (RSS within 4 MB over 4 s of a lock-step run); a
      seventh connection from the same address is closed unanswered.
usage: view_browser.py HYDROTHERM_BINARY SOURCE_DIR
"""
import http.client
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service

BIN, SRC = sys.argv[1], sys.argv[2]
SCN = os.path.join(SRC, "examples/thesis/test01.yaml")
TMP = tempfile.mkdtemp(prefix="ht_view_")
procs = []


def fail(msg):
    print("FAIL: " + msg)
    # what the programs said, to tell a failure of the view from one of the
    # machine (a process that could not start, a port taken)
    for name in sorted(os.listdir(TMP)):
        if name.endswith(".err"):
            lines = text(os.path.join(TMP, name)).splitlines()
            print("--- %s (last lines):" % name)
            for line in lines[-6:]:
                print("    " + line)
    sys.exit(1)


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def start(args, name):
    err = open(os.path.join(TMP, name + ".err"), "w+")
    p = subprocess.Popen([BIN] + args, stdout=err, stderr=err)
    procs.append(p)
    return p, err.name


def start_listening(make_args, name, ready, secs):
    """Starts the program make_args(port) on a port free when chosen, until its
    stderr has ready(port); a port taken by another program between the
    choice and the bind (other tests run beside this one) is chosen again.
    Returns (process, stderr file, port)."""
    for attempt in range(5):
        port = free_port()
        p, err = start(make_args(port), "%s_%d" % (name, attempt))
        end = time.time() + secs
        while time.time() < end:
            if ready(port) in text(err):
                return p, err, port
            if p.poll() is not None:
                break
            time.sleep(0.05)
        if p.poll() is None or "in use" not in text(err):
            fail("timed out (%g s) waiting for %s to listen" % (secs, name) if p.poll() is None else
                 "%s exited %d before it listened: %s" % (name, p.returncode, text(err).strip()))
    fail("%s found no free port in 5 tries" % name)


def wait_progress(pred, count, stall_s, what):
    """Waits until pred(), as long as count() keeps growing: a loaded machine
    makes a run slower, not stuck; stall_s without progress is a failure."""
    last, t_last = count(), time.time()
    while not pred():
        n = count()
        if n != last:
            last, t_last = n, time.time()
        elif time.time() - t_last > stall_s:
            fail("no progress for %g s (at %s) waiting for %s" % (stall_s, last, what))
        time.sleep(0.05)


def wait_for(pred, secs, what):
    end = time.time() + secs
    while time.time() < end:
        v = pred()
        if v:
            return v
        time.sleep(0.05)
    fail("timed out (%g s) waiting for %s" % (secs, what))


def text(path):
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return ""


def vbench(extra):
    """A lock-step virtual bench that ends by itself when its controller has
    gone (--once).  Its watchdog is wall time: in lock-step a loaded machine
    can leave the controller without the processor for longer than the
    default 0.5 s, which would trip it (a fault of the bench, not of the
    view), so it is 60 s here."""
    p, err, port = start_listening(lambda port: ["virtual-bench", SCN, "--listen", "127.0.0.1:%d" % port,
                                                 "--lockstep", "--once", "--watchdog", "6000"] + extra,
                                   "vb%d" % len(vbs), lambda port: "listening on", 60)
    vbs.append((p, err))
    return port


def vbench_ended(p, err):
    """The virtual bench (--once) ends by itself, status 0, once its bench has gone."""
    try:
        rc = p.wait(90)
    except subprocess.TimeoutExpired:
        fail("the virtual bench (--once) still serves 90 s after its bench has gone")
    if rc != 0 or "(the controller has gone)" not in text(err):
        fail("the virtual bench (--once) ended with %d: %s" % (rc, text(err).strip().splitlines()[-1:]))


def bench_view(vb, args, name):
    """bench --view on a free port against the virtual bench on port vb."""
    return start_listening(lambda port: ["bench", SCN, "--io", "modbus-tcp://127.0.0.1:%d" % vb, "--lockstep"] + args +
                           ["--view", "127.0.0.1:%d" % port], name,
                           lambda port: "view on http://127.0.0.1:%d/" % port, 60)


def log_rows(path):
    cols, rows = None, []
    for line in text(path).splitlines():
        if line.startswith("#"):
            continue
        if cols is None:
            cols = line.split(",")
            continue
        rows.append(dict(zip(cols, (float(x) for x in line.split(",")))))
    return rows


def request(port, method, path, headers=None, host=None):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
    c.putrequest(method, path, skip_host=host is not None)
    if host is not None:
        c.putheader("Host", host)
    for k, v in (headers or {}).items():
        c.putheader(k, v)
    c.endheaders()
    r = c.getresponse()
    r.read()
    c.close()
    return r.status


def browser():
    o = Options()
    o.add_argument("--headless=new")
    o.add_argument("--no-sandbox")
    o.add_argument("--disable-gpu")
    o.add_argument("--disable-dev-shm-usage")
    o.add_argument("--window-size=1400,1100")
    o.add_argument("--user-data-dir=" + os.path.join(TMP, "chrome%d" % len(procs)))
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)


def close_to(a, b):
    if a is None or b is None:
        return a is None and (b is None or b != b)
    return abs(a - b) <= 1e-5 * max(1.0, abs(b))


drivers = []
vbs = []
try:
    # (a) the charts follow the log; the open thermocouple lights the fault
    vb = vbench(["--open-thermocouple-at", "450"])
    log = os.path.join(TMP, "a.csv")
    bench, berr, vport = bench_view(vb, ["--duration", "600", "--out", log, "--view-linger", "600"], "bench_a")
    d = browser()
    drivers.append(d)
    d.get("http://127.0.0.1:%d/" % vport)
    wait_progress(lambda: "# end:" in text(log), lambda: len(text(log)), 30, "the bench run to end")
    rows = log_rows(log)
    if len(rows) < 2:
        fail("the log has %d rows" % len(rows))
    last_t = rows[-1]["t_s"]
    view = wait_for(lambda: (lambda v: v if v and v.get("last") and v["last"]["t"] >= rows[-2]["t_s"] - 1e-9 else None)(
        d.execute_script("return window.htView")), 10, "the page to show the end of the run")
    last = view["last"]
    match = [r for r in rows[-2:] if abs(r["t_s"] - last["t"]) < 1e-6]
    if not match:
        fail("the page's last sample t = %s is neither of the log's last two rows (%s, %s)" %
             (last["t"], rows[-2]["t_s"], last_t))
    r = match[0]
    for key, col in (("Te", "T_engine_K"), ("Tr", "T_radiator_K"), ("fan", "fan_rpm"), ("pump", "pump_rpm"),
                     ("ufan", "u_fan_V"), ("upump", "u_pump_V"), ("Q", "Q_in_W"), ("dfan", "duty_fan"),
                     ("Tref", "T_ref_K")):
        if not close_to(last[key], r[col]):
            fail("the page's last %s = %s, the log's %s at t = %s is %s" % (key, last[key], col, r["t_s"], r[col]))
    # the charts are drawn at most 0.5 s after the header (the page draws
    # when a pixel would change, at the latest 0.5 s after a sample)
    def chart_last():
        v = json.loads(d.find_element("id", "c_temp").get_attribute("data-last") or "null")
        return v if v and close_to(v[0], r["T_engine_K"]) else None
    wait_for(chart_last, 5, "the temperature chart's data-last to be the log's T_engine_K %s" % r["T_engine_K"])
    for ind in ("fault", "sensor"):
        st = d.find_element("id", ind).get_attribute("data-state")
        if st != "on":
            fail("the %s indicator is '%s' after the open thermocouple" % (ind, st))
    t_fault = float(re.search(r"# fault at t_s=([0-9.]+)", text(log)).group(1))
    t_first = d.execute_script("return (function(){const f=window.htFirstFault; return f===undefined?null:f})()")
    if t_first is None:
        fail("the page has no faulted sample")
    if not (t_fault - 1e-6 <= t_first <= t_fault + 1.01):
        fail("the page's first faulted sample is at %s s, the log's fault at %s s" % (t_first, t_fault))
    if t_fault < 449 or t_fault > 451:
        fail("the log's fault is at %s s, the thermocouple opened at 450 s" % t_fault)
    shot = os.environ.get("HT_VIEW_SCREENSHOT")
    if shot:
        d.find_element("css selector", '#win button[data-w="0"]').click()
        time.sleep(0.5)
        d.save_screenshot(shot)
    # a reconnect shows the history again
    d.refresh()
    v2 = wait_for(lambda: (lambda v: v if v and v.get("last") and v["history"] > 0 and
                           abs(v["last"]["t"] - last["t"]) < 1e-6 else None)(d.execute_script("return window.htView")),
                  10, "the reloaded page to show the history and the same last sample")
    if v2["n"] < 500:
        fail("the reloaded page has %d samples of a 600 s run (1 Hz history)" % v2["n"])
    bench.send_signal(signal.SIGTERM)
    bench.wait(30)
    vbench_ended(*vbs[-1])
    print("ok (a): the page's last sample is the log's at t = %s s; fault and sensor on; first fault at %s s "
          "(log %s s); %d samples again after a reload" % (last["t"], t_first, t_fault, v2["n"]))

    # (b) control: the token, the Host and the Origin
    vb = vbench([])
    log = os.path.join(TMP, "b.csv")
    bench, berr, vport = bench_view(vb, ["--duration", "100000", "--out", log, "--view-control"], "bench_b")
    m = wait_for(lambda: re.search(r"control token ([0-9a-f]{32})", text(berr)), 10, "the control token")
    token = m.group(1)
    self_host = "127.0.0.1:%d" % vport
    checks = [
        ("POST", {}, None, 403, "no token"),
        ("POST", {"X-HT-Token": "0" * 32}, None, 403, "a wrong token"),
        ("POST", {"X-HT-Token": token, "Origin": "http://evil.example"}, None, 403, "a foreign Origin"),
        ("POST", {"X-HT-Token": token}, "evil.example:%d" % vport, 403, "a foreign Host"),
        ("GET", {"X-HT-Token": token}, None, 405, "a GET"),
    ]
    for method, hdr, host, want, what in checks:
        got = request(vport, method, "/api/safe-state", hdr, host)
        if got != want:
            fail("an action with %s answered %d, expected %d" % (what, got, want))
    if request(vport, "GET", "/" + "a" * 300) != 414:
        fail("a 300-character URL was not refused with 414")
    wait_for(lambda: len(log_rows(log)) > 100, 20, "the bench to run")
    time.sleep(0.3)
    if "# fault" in text(log):
        fail("a refused request tripped the bench: " + re.search(r"# fault.*", text(log)).group(0))
    # the watchdog reset with the token: written to the bench and logged, no fault
    if request(vport, "POST", "/api/watchdog-reset", {"X-HT-Token": token}) != 200:
        fail("the watchdog reset with the token was not accepted")
    wait_for(lambda: re.search(r"^# operator at t_s=[0-9.]+: watchdog reset requested \(view console\): written$",
                               text(log), re.M), 10, "the watchdog reset in the log")
    if "# fault" in text(log):
        fail("the watchdog reset tripped the bench")
    d = browser()
    drivers.append(d)
    d.get("http://%s/" % self_host)
    wait_for(lambda: d.find_element("id", "safe").is_displayed(), 10, "the safe-state button")
    d.find_element("id", "token").send_keys(token)
    d.find_element("id", "safe").click()
    wait_for(lambda: "operator asked for the safe state" in text(log), 10, "the operator's fault in the log")
    if not re.search(r"^# operator at t_s=[0-9.]+: safe state requested \(view console\)$", text(log), re.M):
        fail("the log has no line for the operator's action")
    wait_for(lambda: d.find_element("id", "fault").get_attribute("data-state") == "on", 10, "the fault indicator")
    if d.execute_script("return window.htView.lastAction") != 200:
        fail("the button's POST was not accepted")
    bench.send_signal(signal.SIGTERM)
    rc = bench.wait(30)
    vbench_ended(*vbs[-1])
    if rc != 1:
        fail("bench after the operator's safe state exited %d, expected 1 (a fault)" % rc)
    if "safe state requested from 127.0.0.1" not in text(berr):
        fail("the terminal does not say who asked for the safe state")
    # a read-only view refuses the action whatever the token
    vb = vbench([])
    bench, berr, vport = bench_view(vb, ["--duration", "100000"], "bench_c")
    wait_for(lambda: "read-only" in text(berr), 10, "the read-only view")
    if request(vport, "POST", "/api/safe-state", {"X-HT-Token": token}) != 403:
        fail("a read-only view did not refuse the action")
    print("ok (b): refused without the token, with a wrong one, a foreign Origin or Host (403), a GET (405), "
          "a long URL (414), on a read-only view (403); the button with the token tripped the bench")
    # (c) clients that ask for the events and never read: the bench's memory
    # stays put; one connection more than the per-address limit is closed
    def rss_kb():
        for line in text("/proc/%d/status" % bench.pid).splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
        return 0
    stalled = []
    for _ in range(6):
        k = socket.create_connection(("127.0.0.1", vport), timeout=5)
        k.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        k.sendall(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n\r\n" % vport)
        head = k.recv(12)  # its answer begins; from now on it is not read
        if not head.startswith(b"HTTP/1.1 200"):
            fail("stalled client %d was not served: %r" % (len(stalled) + 1, head))
        stalled.append(k)
    time.sleep(1.0)
    rss0 = rss_kb()
    time.sleep(4.0)  # the run goes on (lock-step: thousands of samples a second)
    rss1 = rss_kb()
    if rss1 - rss0 > 4096:
        fail("six clients that do not read grew the bench from %d to %d kB" % (rss0, rss1))
    extra = socket.create_connection(("127.0.0.1", vport), timeout=5)
    extra.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n\r\n" % vport)
    try:
        got = extra.recv(100)
    except (ConnectionResetError, socket.timeout):
        got = b""
    if got:
        fail("a seventh connection from one address was served: %r" % got[:40])
    for k in stalled + [extra]:
        k.close()
    bench.send_signal(signal.SIGTERM)
    bench.wait(30)
    vbench_ended(*vbs[-1])
    print("ok (c): six stalled clients: the bench's RSS %d -> %d kB; a seventh connection closed" % (rss0, rss1))
    print("PASS")
finally:
    for d in drivers:
        try:
            d.quit()
        except Exception:
            pass
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()
    subprocess.run(["rm", "-rf", TMP])
