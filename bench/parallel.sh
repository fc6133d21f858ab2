#!/usr/bin/env bash
# bench/parallel.sh -- independent runs in parallel (--jobs and MPI).
#
#   bench/parallel.sh BUILD_DIR OUT_DIR [--quick]
#
# Whole-process wall times (date +%s.%N around each command, output to files
# in OUT_DIR/parallel) of
#   1. hydrotherm campaign (tests 1-10) with --jobs 1 and --jobs 2;
#   2. hydrotherm sweep of 100 points of Test 1 at 400 s (--vary Q_in_W over
#      8-12 kW) with --jobs 1 and --jobs 2;
#   3. the same sweep under mpirun -n 1 and -n 2 (loopback; skipped without
#      MPI), one thread per rank.
# Each pair runs back to back, alternating, REPEAT times (default 3, --quick 1:
# the campaign at 400 s, 20 sweep points); the median walls, their ratio, the
# median CPU seconds (user + sys, /usr/bin/time) and the second run's CPU/wall
# (the cores it got) are printed and written to OUT_DIR/parallel.txt.  Outputs of each pair are
# compared byte for byte (campaign: the CSVs).  Nothing here asserts a time.
set -euo pipefail
build=$1
out=$2/parallel
quick=0
[ "${3:-}" = --quick ] && quick=1
bin=$build/hydrotherm
mkdir -p "$out"
cd "$out"
repeat=3
npts=100
camp=()
if [ $quick = 1 ]; then
  repeat=1
  npts=20
  camp=(--set duration_s=400)
fi
export OMPI_MCA_btl=self,tcp OMPI_MCA_btl_tcp_if_include=lo OMPI_MCA_oob_tcp_if_include=lo

# one run: "wall_s cpu_s" (cpu = user + sys of the process and its children)
wall() {
  local tf
  tf=$(mktemp)
  /usr/bin/time -f "%e %U %S" -o "$tf" "$@" >/dev/null 2>&1 || true
  awk '{ printf "%.3f %.3f\n", $1, $2 + $3 }' "$tf"
  rm -f "$tf"
}
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

# pair NAME "CMD1" "CMD2": runs both REPEAT times, alternating.  Prints the
# median walls, their ratio, the median CPU seconds and the CPU/wall of the
# second (how many cores it got: 2 on an idle 2-core machine)
pair() {
  local name=$1 c1=$2 c2=$3 a=() b=() ca=() cb=() w c
  for _ in $(seq 1 $repeat); do
    read -r w c < <(eval wall "$c1")
    a+=("$w"); ca+=("$c")
    read -r w c < <(eval wall "$c2")
    b+=("$w"); cb+=("$c")
  done
  local m1 m2 k1 k2
  m1=$(printf '%s\n' "${a[@]}" | median)
  m2=$(printf '%s\n' "${b[@]}" | median)
  k1=$(printf '%s\n' "${ca[@]}" | median)
  k2=$(printf '%s\n' "${cb[@]}" | median)
  awk -v n="$name" -v m1="$m1" -v m2="$m2" -v k1="$k1" -v k2="$k2" -v r1="${a[*]}" -v r2="${b[*]}" 'BEGIN {
    printf "%-34s %8.2f %8.2f %7.2fx %7.2f %7.2f %6.2f   (walls: %s | %s)\n", n, m1, m2, m1 / m2, k1, k2, k2 / m2, r1, r2 }'
}

sw=(sweep --set duration_s=400 --vary Q_in_W=8000:12000:$npts -q)
{
  echo "parallel runs (median of $repeat whole-process runs each; nproc $(nproc); load $(cut -d' ' -f1-3 /proc/loadavg)):"
  printf '%-34s %8s %8s %8s %7s %7s %6s\n' run "1 wall_s" "2 wall_s" ratio "1 cpu_s" "2 cpu_s" "2 cores"
  pair "campaign, --jobs 1 | --jobs 2" \
    "$bin campaign ${camp[*]} --out c1 --jobs 1 -q" "$bin campaign ${camp[*]} --out c2 --jobs 2 -q"
  pair "sweep $npts pts, --jobs 1 | --jobs 2" \
    "$bin ${sw[*]} --out s1.csv --jobs 1" "$bin ${sw[*]} --out s2.csv --jobs 2"
  if ldd "$bin" | grep -c libmpi >/dev/null && command -v mpirun >/dev/null; then
    # not bound to cores: the machine is shared (docs/scaling.md)
    mr="mpirun --bind-to none --oversubscribe --allow-run-as-root"
    pair "sweep $npts pts, mpirun -n 1 | -n 2" \
      "$mr -n 1 $bin ${sw[*]} --out m1.csv" "$mr -n 2 $bin ${sw[*]} --out m2.csv"
    cmp -s s1.csv m2.csv && echo "  sweep outputs: --jobs 1, --jobs 2, -n 1, -n 2 byte for byte equal" ||
      echo "  sweep outputs DIFFER (mpirun)"
  else
    echo "sweep under mpirun: skipped (hydrotherm built without MPI)"
  fi
  cmp -s s1.csv s2.csv || echo "  sweep outputs DIFFER (--jobs)"
  same=1
  for f in c1/*.csv; do cmp -s "$f" "c2/$(basename "$f")" || same=0; done
  [ $same = 1 ] && echo "  campaign CSVs: --jobs 1 and --jobs 2 byte for byte equal" || echo "  campaign CSVs DIFFER"
  awk -F, 'NR > 1 { s += $7; r += $8 } END { printf "  sweep: %d points, %d steps, %d rhs_evals in all\n", NR - 1, s, r }' s1.csv
} | tee "$2/parallel.txt"
