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
SYM='^(ht|hy|th)_'
# nm of one file: defined (global) or undefined symbols, one name a line
defined() {
  case $1 in
  *.so*) nm -D --defined-only "$1" ;;
  *) nm --defined-only "$1" ;;
  esac 2>/dev/null | awk -v re="$SYM" 'NF == 3 && $2 ~ /^[A-Z]$/ && $3 ~ re {print $3}'
}
undefined() {
  case $1 in
  *.so*) nm -D -u "$1" ;;
  *) nm -u "$1" ;;
  esac 2>/dev/null | awk -v re="$SYM" '$1 == "U" && $2 ~ re {print $2}'
}

# who defines what: "SYMBOL LAYER"
while IFS='|' read -r layer uses api headers files; do
  for f in $files; do
    [ -e "$f" ] || { echo "FAIL: $layer: object file $f is not built"; exit 1; }
    defined "$f" | sed "s/\$/ $layer/"
  done
done <"$tab" | sort -u >"$T/defs"
dups=$(awk '{n[$1]++; l[$1] = l[$1] " " $2} END {for (s in n) if (n[s] > 1) print s ":" l[s]}' "$T/defs")
[ -z "$dups" ] || { echo "FAIL: defined by more than one layer: $dups"; exit 1; }

bad=0
nuse=0
: >"$T/used_edges"
while IFS='|' read -r layer uses api headers files; do
  for f in $files; do undefined "$f"; done | sort -u >"$T/u_$layer"
  while read -r sym; do
    owner=$(awk -v s="$sym" '$1 == s {print $2; exit}' "$T/defs")
    if [ -z "$owner" ]; then
      echo "FAIL: layer $layer uses $sym, which no layer defines"
      bad=1
      continue
    fi
    [ "$owner" = "$layer" ] && continue
    nuse=$((nuse + 1))
    if [[ " $uses " == *" $owner "* ]]; then
      echo "$layer $owner" >>"$T/used_edges"
    elif [[ " $api " == *" $owner "* ]]; then
      echo "$layer $owner" >>"$T/used_edges"
      # through an API edge: a function of the owner's public headers only
      hs=$(awk -F'|' -v l="$owner" '$1 == l {print $4}' "$tab")
      found=0
      for h in $hs; do
        grep -qE "[^a-zA-Z0-9_]$sym[[:space:]]*\(" "$src/include/hydrotherm/$h" && found=1
      done
      if [ $found = 0 ]; then
        echo "FAIL: layer $layer uses $sym of layer $owner, which none of $owner's public headers ($hs) declares: $layer may use $owner's public API only"
        bad=1
      fi
    else
      echo "FAIL: layer $layer uses $sym, which belongs to layer $owner: $layer -> $owner is no edge of the layer table (plugin/CMakeLists.txt, ht_layer($layer ...))"
      bad=1
    fi
  done <"$T/u_$layer"
done <"$tab"
[ $bad = 0 ] || exit 1
echo "symbols: the $nuse uses of other layers' ht_/hy_/th_ symbols follow the table's edges"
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
