#!/usr/bin/env bash
# cli_view.sh -- the live bench console in a real browser: headless Chromium
# (selenium, Debian's python3-selenium for /usr/bin/python3) against
# `hydrotherm bench --view` driving a lock-step `hydrotherm virtual-bench`, all
# on loopback (tests/view_browser.py says what it checks).  Skipped (77) when
# chromium, chromedriver or selenium are missing.
# HT_VIEW_SCREENSHOT=FILE.png keeps a screenshot of the page.
# usage: cli_view.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
PY=/usr/bin/python3
if ! [ -x "$PY" ] || ! "$PY" -c 'import selenium' 2>/dev/null || ! command -v chromedriver >/dev/null ||
  ! { command -v chromium >/dev/null || command -v chromium-browser >/dev/null; }; then
  echo "skipped: needs chromium, chromium-driver and python3-selenium"
  exit 77
fi
exec "$PY" "$(dirname "$0")/view_browser.py" "$1" "$2"
