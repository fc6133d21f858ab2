#!/usr/bin/env bash
# cli_params_doc.sh -- docs/params.md is the current output of
# `hydrotherm params --markdown` (regenerate it with that command).
# usage: cli_params_doc.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
bin=$1
src=$2
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
"$bin" params --markdown >"$tmp" || { echo "FAIL: hydrotherm params --markdown failed"; exit 1; }
if ! diff -u "$src/docs/params.md" "$tmp"; then
  echo "FAIL: docs/params.md is out of date: run"
  echo "  hydrotherm params --markdown > docs/params.md"
  exit 1
fi
"$bin" params >"$tmp" || { echo "FAIL: hydrotherm params failed"; exit 1; }
n=$(grep -c '^    source: ' "$tmp")
[ "$n" -gt 50 ] || { echo "FAIL: hydrotherm params lists only $n keys"; exit 1; }
echo "docs/params.md is up to date ($n keys)"
