#!/usr/bin/env bash
# cli_options.sh -- the option table: for every command, each option its
# --help lists is accepted by that command (given with a value of its kind,
# then --help: the parser takes it and prints the help, exit 0, nothing run;
# the value options of a command in one command line, each flag alone),
# a misspelt option is refused with exit 2 and one line naming the option it
# meant ("did you mean"), a bad value is one line naming the option, and no
# option is listed twice.
# usage: cli_options.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "${2:-.}"

# a value of the kind the help's metavar names
value_for() {
  case "$1" in
    fan\|pump) echo fan ;;
    pid\|lqi\|mpc) echo lqi ;;
    e=W,m=W,p=W) echo e=1,m=0,p=0.002 ;;
    entu\|nusselt) echo entu ;;
    KEY=VALUE) echo duration_s=1 ;;
    KEY=A:B:N) echo Q_in_W=8000:9000:2 ;;
    KEY=SPEC) echo Q_in_W=uniform:8000:9000 ;;
    A:B:N) echo 1:2:2 ;;
    A\[:S:B\]) echo 0:1:2 ;;
    HOST:PORT) echo 127.0.0.1:1502 ;;
    URI) echo replay:x.csv ;;
    LIST) echo 1 ;;
    KIND) echo servo ;;
    NAME) echo cvode ;;
    VERSION) echo 3 ;;
    FILE | FIG | DIR) echo x.csv ;;
    *) echo 5 ;;
  esac
}

# every command of the program's command table (as `hydrotherm --help` lists it)
commands=$(ht_commands "$bin")
[ "$(wc -w <<<"$commands")" -ge 10 ] || fail "hydrotherm --help lists too few commands: $commands"
for c in $commands; do
  "$bin" "$c" --help >help.txt 2>err.txt || { fail "$c --help: exit $?: $(cat err.txt)"; continue; }
  grep -q "^usage: hydrotherm $c" help.txt || fail "$c --help: no usage line"
  # option lines: "  --name ARG   help" or "  -q, --name   help"
  # (a flag has its help two or more spaces after the name, a value its metavar one space after)
  opts=$(grep -E '^  (-[a-z], )?--[A-Za-z]' help.txt |
    sed -E 's/^  (-[a-z], )?(--[A-Za-z0-9-]+)( [^ ]+)?( .*)?$/\2\3/')
  [ -n "$opts" ] || { fail "$c --help lists no options"; continue; }
  dup=$(grep -E '^  (-[a-z], )?--[A-Za-z]' help.txt | sed -E 's/^  (-[a-z], )?//' | awk '{print $1}' | sort | uniq -d)
  [ -z "$dup" ] || fail "$c --help lists $dup twice"
  # The options that take a value, all in one command line before --help: the
  # parser takes each with its value (a value option it took for a flag would
  # leave its value a stray argument, as alone).  When that line fails, each
  # alone, to name the one refused.  A flag alone before --help: a flag the
  # parser took for a value option would swallow --help.
  vals=()
  while read -r name arg; do
    [ -n "$arg" ] && vals+=("$name" "$(value_for "$arg")")
  done <<<"$opts"
  batch=1
  if [ ${#vals[@]} -gt 0 ]; then
    "$bin" "$c" "${vals[@]}" --help >out.txt 2>err.txt && grep -q "^usage: hydrotherm $c" out.txt || batch=0
  fi
  n=0
  while read -r name arg; do
    [ "$name" = "--help" ] && continue
    n=$((n + 1))
    [ -n "$arg" ] && [ $batch = 1 ] && continue
    if [ -n "$arg" ]; then
      "$bin" "$c" "$name" "$(value_for "$arg")" --help >out.txt 2>err.txt
    else
      "$bin" "$c" "$name" --help >out.txt 2>err.txt
    fi
    rc=$?
    [ $rc -eq 0 ] || fail "$c $name ($arg): exit $rc: $(cat err.txt)"
    grep -q "^usage: hydrotherm $c" out.txt || fail "$c $name: the help did not follow"
  done <<<"$opts"
  [ $batch = 1 ] || echo "note: $c: its value options together were refused; each was tried alone"
  # a misspelt option: its first letter doubled
  first=$(awk 'NR == 1 {print $1}' <<<"$opts")
  typo="--${first:2:1}${first:2}"
  "$bin" "$c" "$typo" >out.txt 2>err.txt
  rc=$?
  [ $rc -eq 2 ] || fail "$c $typo: exit $rc, expected 2"
  [ "$(wc -l <err.txt)" -eq 1 ] || fail "$c $typo: stderr not one line: $(cat err.txt)"
  grep -qF "hydrotherm: $c: unknown option '$typo'; did you mean '$first'?" err.txt ||
    fail "$c $typo: no 'did you mean $first': $(cat err.txt)"
  echo "ok: $c: $n options accepted; $typo -> $(cat err.txt)"
done

# a bad value: one line naming the command, the option, what it expects and what it got
"$bin" run --every x >out.txt 2>err.txt
[ $? -eq 2 ] || fail "run --every x: expected exit 2"
grep -qxF "hydrotherm: run: --every: expected an integer >= 1, got 'x'" err.txt ||
  fail "run --every x: $(cat err.txt)"
"$bin" lag --actuator blower >out.txt 2>err.txt
[ $? -eq 2 ] || fail "lag --actuator blower: expected exit 2"
grep -qxF "hydrotherm: lag: --actuator: expected fan or pump, got 'blower'" err.txt ||
  fail "lag --actuator blower: $(cat err.txt)"
"$bin" campaign --jobs 0 >out.txt 2>err.txt
[ $? -eq 2 ] || fail "campaign --jobs 0: expected exit 2"
grep -qF "hydrotherm: campaign: --jobs: expected an integer in [1, 256], got '0'" err.txt ||
  fail "campaign --jobs 0: $(cat err.txt)"
"$bin" run --every >out.txt 2>err.txt
[ $? -eq 2 ] && grep -qF -- "--every: expected a value" err.txt || fail "run --every (no value): $(cat err.txt)"
"$bin" run --quiet=1 >out.txt 2>err.txt
[ $? -eq 2 ] && grep -qF -- "--quiet: takes no value" err.txt || fail "run --quiet=1: $(cat err.txt)"
# --name=VALUE is --name VALUE
"$bin" lag --actuator=pump --help >/dev/null 2>err.txt || fail "lag --actuator=pump: $(cat err.txt)"
[ ! -e x.csv ] || fail "a file was written"

if [ $fails -ne 0 ]; then
  echo "$fails failure(s)"
  exit 1
fi
echo "all passed"
