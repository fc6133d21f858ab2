#!/usr/bin/env bash
# cli_clean_text.sh -- what a user reads carries no development history: the
# public headers (include/), README.md, CHANGELOG.md, docs/*.md,
# bench/README.md, the output of `hydrotherm params` (plain and --markdown)
# and the manual page (`hydrotherm --man`: every command's help) name no issue number
# ("issue" and a number), no citation of a design file that is not in the
# repository (the design notes are docs/design-notes.md) and no date
# (20NN-NN-NN).
# usage: cli_clean_text.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
bin=$(realpath "$1")
src=$(realpath "$2")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$bin" params >"$tmp/params.txt" || { echo "FAIL: hydrotherm params failed"; exit 1; }
"$bin" params --markdown >"$tmp/params.md" || { echo "FAIL: hydrotherm params --markdown failed"; exit 1; }
"$bin" --man >"$tmp/man.roff" || { echo "FAIL: hydrotherm --man failed"; exit 1; }

passed=0
failed=0
# check LABEL FILE...: none of the patterns occurs in the files
check() {
  local label=$1 hits
  shift
  hits=$(grep -HnE -i -e 'issue [0-9]' -e 'DESIGN\.md' -e '20[0-9]{2}-[0-9]{2}-[0-9]{2}' "$@")
  if [ -z "$hits" ]; then
    passed=$((passed + 1))
  else
    echo "FAIL: $label:"
    printf '%s\n' "$hits" | sed "s|^$src/||; s|^$tmp/|hydrotherm |" | sed 's/^/  /'
    failed=$((failed + 1))
  fi
}

headers=$(find "$src/include" -type f \( -name '*.h' -o -name '*.hpp' \) | sort)
[ -n "$headers" ] || { echo "FAIL: no headers under $src/include"; exit 1; }
for f in $headers; do check "${f#"$src"/}" "$f"; done
for f in "$src/README.md" "$src/CHANGELOG.md" "$src"/docs/*.md "$src/bench/README.md"; do check "${f#"$src"/}" "$f"; done
check "hydrotherm params" "$tmp/params.txt"
check "hydrotherm params --markdown" "$tmp/params.md"
check "hydrotherm --man" "$tmp/man.roff"

echo "cli_clean_text: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
