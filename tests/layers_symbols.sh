#!/usr/bin/env bash
# layers_symbols.sh -- the layer graph of plugin/CMakeLists.txt (the ht_layer
# table), checked where the include paths cannot see it:
#   (a) every ht_, hy_ and th_ symbol a layer's objects use (nm -u) is defined
#       by the layer itself, by a layer it USES, or by a layer whose API it
#       may use; through an API edge only functions a public header of that
#       layer declares.  A new edge (plugin/control calling ht_config_get)
#       fails here, naming the layer, the symbol and the layer it belongs to;
#   (b) docs/architecture.md ("Layers") lists exactly the table's edges.
# usage: layers_symbols.sh LAYERS_TXT SOURCE_DIR
#   LAYERS_TXT: build/plugin/layers.txt, written from the table at configure
#   time, one line per layer: LAYER|USES|API|PUBLIC HEADERS|OBJECT FILES
set -u
tab=$1
src=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
[ -s "$tab" ] || { echo "FAIL: no layer table $tab"; exit 1; }
# Every ht_, hy_ and th_ symbol of the layers' files, one line "LAYER D|U SYMBOL"
# (D: defined, global; U: used, undefined): one nm over all the files (nm -D
# for shared libraries), named back to their layer through the table.  The
# work of (a) is then one awk pass: a fork per symbol made this test cost
# 17 CPU seconds.
sofiles=
objfiles=
while IFS='|' read -r layer uses api headers files; do
  for f in $files; do
    [ -e "$f" ] || { echo "FAIL: $layer: object file $f is not built"; exit 1; }
    case $f in
    *.so*) sofiles="$sofiles $f" ;;
    *) objfiles="$objfiles $f" ;;
    esac
  done
done <"$tab"
{
  [ -z "$sofiles" ] || nm -A -D $sofiles
  [ -z "$objfiles" ] || nm -A $objfiles
} 2>/dev/null | awk -v tab="$tab" '
  BEGIN { FS = "|"; while ((getline l < tab) > 0) { split(l, c, "|"); n = split(c[5], fs, " "); for (i = 1; i <= n; ++i) of[fs[i]] = of[fs[i]] " " c[1] }; FS = " " }
  # "FILE:ADDR T NAME", "FILE:MEMBER:ADDR T NAME" (archives), "FILE: U NAME"
  $3 ~ /^(ht|hy|th)_/ { f = $1; sub(/:.*/, "", f); if (!(f in of)) next
    k = ($2 == "U") ? "U" : ($2 ~ /^[A-Z]$/) ? "D" : ""; if (k == "") next
    n = split(of[f], ls, " "); for (i = 1; i <= n; ++i) print ls[i], k, $3 }' | sort -u >"$T/syms"
dups=$(awk '$2 == "D" {n[$3]++; l[$3] = l[$3] " " $1} END {for (s in n) if (n[s] > 1) print s ":" l[s]}' "$T/syms")
[ -z "$dups" ] || { echo "FAIL: defined by more than one layer: $dups"; exit 1; }

# (a) each use: defined by the layer, by a layer it USES, or through an API
# edge by a function one of the owner's public headers declares (a line with
# "SYMBOL (" not preceded by an identifier character)
awk -v tab="$tab" -v inc="$src/include/hydrotherm" -v edges="$T/used_edges" '
  function has(l, list) { return index(" " list " ", " " l " ") > 0 }
  function declared(sym, o_,   n, hs, i, h, j, re) {
    re = "[^a-zA-Z0-9_]" sym "[ \t]*\\("
    n = split(hdr[o_], hs, " ")
    for (i = 1; i <= n; ++i) {
      h = hs[i]
      if (!(h in nl)) { nl[h] = 0; while ((getline line < (inc "/" h)) > 0) text[h, ++nl[h]] = line; close(inc "/" h) }
      for (j = 1; j <= nl[h]; ++j) if (text[h, j] ~ re) return 1
    }
    return 0
  }
  BEGIN { FS = "|"; while ((getline l < tab) > 0) { split(l, c, "|"); order[++nl_] = c[1]; uses[c[1]] = c[2]; api[c[1]] = c[3]; hdr[c[1]] = c[4] }; FS = " "; printf "" > edges }
  $2 == "D" { owner[$3] = $1; next }
  { use[$1] = use[$1] " " $3 }
  END {
    for (k = 1; k <= nl_; ++k) {
      layer = order[k]; n = split(use[layer], us, " ")
      for (i = 1; i <= n; ++i) {
        sym = us[i]
        if (!(sym in owner)) { print "FAIL: layer " layer " uses " sym ", which no layer defines"; bad = 1; continue }
        o = owner[sym]
        if (o == layer) continue
        nuse++
        if (has(o, uses[layer])) print layer, o > edges
        else if (has(o, api[layer])) {
          print layer, o > edges
          if (!declared(sym, o)) { print "FAIL: layer " layer " uses " sym " of layer " o ", which none of " o "'"'"'s public headers (" hdr[o] ") declares: " layer " may use " o "'"'"'s public API only"; bad = 1 }
        } else {
          print "FAIL: layer " layer " uses " sym ", which belongs to layer " o ": " layer " -> " o " is no edge of the layer table (plugin/CMakeLists.txt, ht_layer(" layer " ...))"; bad = 1
        }
      }
    }
    if (bad) exit 1
    print "symbols: the " nuse + 0 " uses of other layers'"'"' ht_/hy_/th_ symbols follow the table'"'"'s edges"
  }' "$T/syms" || exit 1
# edges that carry no call: types, macros and inline code only (informational)
sort -u "$T/used_edges" >"$T/used"
typeonly=
while IFS='|' read -r layer uses api headers files; do
  for u in $uses $api; do
    grep -qx "$layer $u" "$T/used" || typeonly="$typeonly $layer->$u"
  done
done <"$tab"
echo "edges with no call (headers, types, macros):${typeonly:- none}"

# (b) the docs: one line "LAYER -> USES [+ API: API]" per layer, the same set
doc=$src/docs/architecture.md
while IFS='|' read -r layer uses api headers files; do
  line="$layer -> ${uses:--}"
  [ -n "$api" ] && line="$line + API: $api"
  echo "$line"
done <"$tab" | sort >"$T/want"
sed -n '/^## Layers/,/^## /p' "$doc" | grep -E '^ +[a-z][a-z0-9]* +-> ' | tr -s ' ' | sed 's/^ //; s/ $//' | sort >"$T/have"
if ! cmp -s "$T/want" "$T/have"; then
  echo "FAIL: docs/architecture.md (\"Layers\") does not list the layer table's edges:"
  diff "$T/want" "$T/have" | sed -n 's/^< /  missing in the docs: /p; s/^> /  not in the table: /p'
  exit 1
fi
echo "docs: docs/architecture.md lists the $(wc -l <"$T/want") layers' edges of the table"
echo PASS
