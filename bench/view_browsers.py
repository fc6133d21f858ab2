"""view_browsers.py URL N SECONDS -- keeps N headless Chromium pages open on
URL for SECONDS (bench/view_jitter.sh: browsers attached to a bench's view).
Needs Debian's chromium, chromium-driver and python3-selenium (/usr/bin/python3)."""
import os
import sys
import tempfile
import time

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service

url, n, secs = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
tmp = tempfile.mkdtemp(prefix="ht_browsers_")
ds = []
try:
    for i in range(n):
        o = Options()
        for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                  "--window-size=1400,1000", "--user-data-dir=%s/%d" % (tmp, i)):
            o.add_argument(a)
        d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
        d.get(url)
        ds.append(d)
    print("view_browsers: %d pages open on %s" % (len(ds), url), flush=True)
    time.sleep(secs)
finally:
    for d in ds:
        d.quit()
    os.system("rm -rf " + tmp)
