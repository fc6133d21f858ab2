#!/usr/bin/env bash
# bench/output.sh -- what writing results costs.
#
#   bench/output.sh [--runs N] [--build DIR] [--before DIR] [--dir DIR] [--duration S] [--formats]
#                   [--threads]
#
# Runs `hydrotherm run` on Test 1 (2000 s at 10 ms: 200 001 samples, 35
# columns) N times (default 5) each way, in turn (so a load change on a shared
# machine hits every variant alike), and prints the median wall time and the
# median CPU time (user + sys) of the whole process, and each against the
# simulation-only run:
#   sim       --every 1000000000 --out sim.csv  (two rows: t = 0 and the end)
#   csv       --out r.csv                       (every sample)
#   mat       --out r.mat                       (every sample, uncompressed)
#   mat+zlib  --out r.mat --compress
#   null      --out /dev/null                   (formatting without the file system)
#   csv-over  --out r.csv over last run's r.csv (the same, replacing an existing file)
#   mat-over  --out r.mat over last run's r.mat
# Every other variant's file is removed before its run, so it writes a new
# file: on ext4 (auto_da_alloc) a rename over an existing file makes the
# renaming thread allocate the new file's blocks and start its writeback, and
# the old file's pages are freed, in the run's own time (about 0.01 s for the
# CSV and 0.04 s for the MAT file of Test 1 here).
# --before DIR also times DIR/hydrotherm (another build's program, with its
# libraries in DIR: LD_LIBRARY_PATH=DIR), each of its runs next to the same
# run of this build, and prints its table under "before", each variant against
# its own simulation-only run.
# --threads (needs perf) also samples each run's CPU by thread (perf record -e
# task-clock) and prints the median CPU time of the main thread, the one that
# simulates: with a core free for the writer thread this is the run's wall
# time, whatever else shares the machine.
# --formats also builds bench/mat_formats.c (cc + pkg-config matio) and times
# one Test 1-sized data set written as MAT v5, MAT v7.3 (HDF5) and MAT v5+zlib.
# Files go to DIR (default: a temporary directory under /tmp, removed after).
# Nothing here asserts a time.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
build=$src/build
runs=5
before=""
dir=""
duration=""
formats=0
threads=0
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift ;;
    --build) build=$2; shift ;;
    --before) before=$2; shift ;;
    --dir) dir=$2; shift ;;
    --duration) duration=$2; shift ;;
    --formats) formats=1 ;;
    --threads) threads=1 ;;
    -h|--help) sed -n '2,35p' "$0"; exit 0 ;;
    *) echo "output.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
bin=$build/hydrotherm
[ -x "$bin" ] || { echo "output.sh: no $bin (build first: cmake --build $build -j2)" >&2; exit 2; }
[ -z "$before" ] || [ -x "$before/hydrotherm" ] || { echo "output.sh: no $before/hydrotherm" >&2; exit 2; }
[ $threads = 0 ] || command -v perf >/dev/null || { echo "output.sh: --threads needs perf" >&2; exit 2; }
if [ -z "$dir" ]; then
  dir=$(mktemp -d)
  trap 'rm -rf "$dir"' EXIT
fi
set_args=()
[ -n "$duration" ] && set_args=(--set "duration_s=$duration")

names=(sim csv mat mat+zlib null csv-over mat-over)
# each variant's results file ("" for /dev/null) and its options
file_of() {
  case "$1" in
    sim) echo "$dir/sim.csv" ;; csv) echo "$dir/n.csv" ;; mat) echo "$dir/n.mat" ;;
    mat+zlib) echo "$dir/rz.mat" ;; csv-over) echo "$dir/r.csv" ;; mat-over) echo "$dir/r.mat" ;;
  esac
}
args_of() {
  case "$1" in
    sim) echo "--every 1000000000 --out $(file_of sim)" ;;
    mat+zlib) echo "--out $(file_of mat+zlib) --compress" ;;
    null) echo "--out /dev/null" ;;
    *) echo "--out $(file_of "$1")" ;;
  esac
}
builds=(now)
[ -n "$before" ] && builds+=(before)
declare -A wall cpu main
for ((i = 0; i < runs; ++i)); do
  for n in "${names[@]}"; do
    for b in "${builds[@]}"; do
      exe=$bin
      env=()
      if [ "$b" = before ]; then exe=$before/hydrotherm; env=(env "LD_LIBRARY_PATH=$before"); fi
      # a new file, but for the -over variants (and /dev/null)
      case "$n" in *-over | null) ;; *) rm -f "$(file_of "$n")" ;; esac
      prof=()
      [ $threads = 1 ] && prof=(perf record -q -e task-clock -F 1000 -o "$dir/perf.data" --)
      # shellcheck disable=SC2046
      "${env[@]}" "${prof[@]}" /usr/bin/time -o "$dir/time.txt" -f "%e %U %S" "$exe" run --quiet \
        "${set_args[@]}" $(args_of "$n") >/dev/null 2>"$dir/err.txt" ||
        { echo "output.sh: run $n ($b) failed: $(cat "$dir/err.txt")" >&2; exit 1; }
      read -r e u s <"$dir/time.txt"
      if [ $threads = 1 ]; then
        # the main thread: the lowest thread id of the hydrotherm process
        main[$b.$n]+="$(perf report -i "$dir/perf.data" --sort pid --stdio -F period,pid 2>/dev/null |
          awk '$2 ~ /:hydrotherm$/ { split($2, a, ":"); if (!t || a[1] + 0 < t) { t = a[1] + 0; v = $1 } }
               END { printf "%.3f", v / 1e9 }') "
      fi
      wall[$b.$n]+="$e "
      cpu[$b.$n]+="$(awk -v u="$u" -v s="$s" 'BEGIN { printf "%.2f", u + s }') "
    done
  done
done
median() { tr ' ' '\n' <<<"$1" | grep . | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
echo "Test 1${duration:+ for $duration s}, median of $runs runs each ($(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg) at the end)"
for b in "${builds[@]}"; do
  [ "${#builds[@]}" -gt 1 ] && echo "$b: $([ "$b" = before ] && echo "$before/hydrotherm" || echo "$bin")"
  sim_w=$(median "${wall[$b.sim]}")
  sim_c=$(median "${cpu[$b.sim]}")
  printf '%-9s %8s %8s %9s %8s %12s' variant wall_s x_sim cpu_s x_sim bytes
  [ $threads = 1 ] && printf ' %10s %8s' main_cpu_s x_sim
  echo
  sim_m=$([ $threads = 1 ] && median "${main[$b.sim]}" || echo 0)
  for n in "${names[@]}"; do
    w=$(median "${wall[$b.$n]}")
    c=$(median "${cpu[$b.$n]}")
    f=$(file_of "$n")
    sz=$([ -n "$f" ] && stat -c %s "$f" || echo -)
    awk -v n="$n" -v w="$w" -v c="$c" -v sw="$sim_w" -v sc="$sim_c" -v b="$sz" 'BEGIN {
      printf "%-9s %8.2f %8.2f %9.2f %8.2f %12s", n, w, w / sw, c, c / sc, b }'
    if [ $threads = 1 ]; then
      m=$(median "${main[$b.$n]}")
      awk -v m="$m" -v sm="$sim_m" 'BEGIN { printf " %10.3f %8.2f", m, m / sm }'
    fi
    echo
  done
done

if [ $formats = 1 ]; then
  echo
  echo "MAT formats through libmatio, 35 x 200001 doubles, best of 3 (bench/mat_formats.c):"
  # shellcheck disable=SC2046
  cc -O2 -o "$dir/mat_formats" "$here/mat_formats.c" $(pkg-config --cflags --libs matio) -lm
  "$dir/mat_formats" "$dir" 3
fi
