#!/usr/bin/env bash
# cli_studies_outputs.sh -- the outputs of lag, characterize and campaign go
# through the files module (cli_file_open_as with the extensions each takes:
# --csv csv, --plot png|svg|pdf, campaign --out a directory of csv and json)
# and are checked before any run, after the inputs (--params) are loaded:
#   - lag --csv x.txt, characterize --csv over the --params file (as P.yaml and
#     as a P.csv overlay), lag/characterize --plot FIG.gif or a FIG.gp that is
#     a directory, campaign --out FILE, campaign --plot FILE, campaign --params
#     over one of its results CSVs, campaign --plot DIR with a test figure that
#     is a directory: exit 2 with one line, inputs unchanged (cmp), nothing
#     created, no run started.
# usage: cli_studies_outputs.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
BIN=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1
nfail=0
fail() {
  echo "FAIL: $*" >&2
  [ "${HT_KEEP_GOING:-0}" = 1 ] || exit 1
  nfail=$((nfail + 1))
}
printf 'params:\n  K_P: 0.6\n' >P.yaml
cp P.yaml P.csv
cp P.yaml P.orig
printf 'not a directory\n' >FILE
listing() { find . -path ./err.txt -prune -o -path ./out.txt -prune -o -print | sort; }
# refused WHAT PATTERN CMD...: exit 2, one line naming PATTERN, the inputs
# unchanged, no file or directory created, no run's output printed
refused() {
  local what=$1 pat=$2
  shift 2
  local before
  before=$(listing)
  timeout 60 "$BIN" "$@" >out.txt 2>err.txt
  local rc=$?
  [ $rc -eq 2 ] || { fail "$what: exit $rc, expected 2: $(head -c 300 err.txt)"; return; }
  [ "$(wc -l <err.txt)" -eq 1 ] || fail "$what: expected one line, got: $(cat err.txt)"
  grep -q -- "$pat" err.txt || fail "$what: no '$pat' in: $(cat err.txt)"
  cmp -s P.yaml P.orig && cmp -s P.csv P.orig || fail "$what: an input was changed"
  [ "$(cat FILE)" = "not a directory" ] || fail "$what: FILE was changed"
  [ "$before" = "$(listing)" ] || fail "$what: files were created: $(diff <(echo "$before") <(listing) | tr '\n' ' ')"
  [ ! -s out.txt ] || fail "$what: work was done before the refusal: $(head -c 200 out.txt)"
}

refused "lag --csv x.txt" "x.txt" lag --actuator fan --sweep-freq --values 1 --csv x.txt
refused "lag --csv over --params" "P.csv" lag --actuator fan --sweep-J --values 0.1 --params P.csv --csv P.csv
refused "lag --plot x.gif" "x.gif" lag --actuator fan --sweep-freq --values 1 --csv l.csv --plot x.gif
mkdir l.gp
refused "lag --plot l.png with l.gp a directory" "l.gp" lag --actuator fan --sweep-freq --values 1 \
  --csv l.csv --plot l.png
rmdir l.gp
refused "characterize --csv over --params (P.yaml)" "P.yaml" characterize --actuator pump --points 2 \
  --params P.yaml --csv P.yaml
refused "characterize --csv over --params (P.csv)" "P.csv" characterize --actuator pump --points 2 \
  --params P.csv --csv P.csv
refused "characterize --plot c.jpg" "c.jpg" characterize --actuator pump --points 2 --csv c.csv \
  --plot c.jpg
refused "campaign --out FILE" "FILE" campaign --tests 1 --out FILE
refused "campaign --plot FILE" "FILE" campaign --tests 1 --out newdir --plot FILE
mkdir d
cp P.yaml d/test01.csv
cp P.yaml d/orig
refused "campaign --params over its results CSV" "test01.csv" campaign --tests 1 --out d \
  --params d/test01.csv
cmp -s d/test01.csv d/orig || fail "campaign --params d/test01.csv: the input was changed"
mkdir -p figs/test01.png
refused "campaign --plot DIR with DIR/test01.png a directory" "test01.png" campaign --tests 1 \
  --out newdir --plot figs
[ "$nfail" -eq 0 ] || exit 1
echo PASS
