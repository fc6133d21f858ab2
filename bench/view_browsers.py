"""view_browsers.py URL N SECONDS [GO_FILE] -- keeps N headless Chromium pages
open on URL for SECONDS (bench/view_jitter.sh: browsers attached to a bench's
view).  With GO_FILE the browsers are started first on a blank page ("N
browsers ready"), and load URL once GO_FILE exists (at most 300 s later), so
that their start-up is not part of what is measured; "N pages open in S s"
once each page shows a live sample; at the end "N pages used C CPU s in S s",
the CPU time (user + system) of all the browsers' processes from then on: what
the pages cost a machine, a count that does not depend on its load.
Needs Debian's chromium, chromium-driver and python3-selenium (/usr/bin/python3)."""
import os
import signal
import sys
import tempfile
import time

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service

def cpu_s():
    """user + system CPU seconds of this process's descendants (the drivers and browsers)"""
    kids, tick = {}, os.sysconf("SC_CLK_TCK")
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                st = open("/proc/%s/stat" % d).read()
            except OSError:
                continue
            f = st[st.rindex(")") + 2:].split()
            kids[int(d)] = (int(f[1]), (int(f[11]) + int(f[12])) / tick)
    mine, total = {os.getpid()}, 0.0
    for _ in range(8):  # the tree is a few levels deep
        for pid, (ppid, c) in kids.items():
            if ppid in mine and pid not in mine:
                mine.add(pid)
                total += c
    return total


url, n, secs = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
go = sys.argv[4] if len(sys.argv) > 4 else None
tmp = tempfile.mkdtemp(prefix="ht_browsers_")
ds = []
# a SIGTERM (view_jitter.sh ends the browsers so) quits them on the way out:
# without it the browsers outlive this script
signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
try:
    for i in range(n):
        o = Options()
        for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                  "--window-size=1400,1000", "--user-data-dir=%s/%d" % (tmp, i)):
            o.add_argument(a)
        o.page_load_strategy = "none"  # get() returns at once: the pages load side by side
        ds.append(webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o))
    if go:
        print("view_browsers: %d browsers ready" % len(ds), flush=True)
        end = time.time() + 300
        while not os.path.exists(go) and time.time() < end:
            time.sleep(0.02)
    t0 = time.time()
    for d in ds:
        d.get(url)
    # open: the page has a live sample (at most 120 s)
    end = time.time() + 120
    left = list(ds)
    def live(d):
        try:
            return d.execute_script("return !!(window.htView && window.htView.last)")
        except Exception:  # still navigating
            return False
    while left and time.time() < end:
        left = [d for d in left if not live(d)]
        time.sleep(0.05)
    print("view_browsers: %d pages open on %s in %.1f s" % (len(ds) - len(left), url, time.time() - t0), flush=True)
    c0, w0 = cpu_s(), time.time()
    try:
        time.sleep(secs)
    finally:
        print("view_browsers: %d pages used %.2f CPU s in %.1f s" % (len(ds), cpu_s() - c0, time.time() - w0),
              flush=True)
finally:
    for d in ds:
        d.quit()
    os.system("rm -rf " + tmp)
