#!/usr/bin/env bash
# mpirun -n 2 hydrotherm sweep on loopback: the merged output equals the one
# machine's byte for byte (grid and Monte Carlo); a rank killed with kill -9
# takes the job down, and --resume (again under mpirun) runs only the points
# missing from rank 0's journal and gives the same output.
# Skipped (PASS with a note) when the program is built without MPI.
# Args: $1 hydrotherm binary, $2 source dir.
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
if ! ldd "$bin" | grep -q libmpi || ! command -v mpirun >/dev/null; then
  echo "PASS (skipped: hydrotherm is built without MPI, or no mpirun)"
  exit 0
fi
# loopback only: never another network
export OMPI_MCA_btl=self,tcp OMPI_MCA_btl_tcp_if_include=lo OMPI_MCA_oob_tcp_if_include=lo
export OMPI_MCA_btl_vader_single_copy_mechanism=none
mpi() { timeout 120 mpirun -n "$1" --bind-to none --oversubscribe --allow-run-as-root "${@:2}"; }

grid=(--set duration_s=100 --vary Q_in_W=8000:12000:5 --vary K_P=0.5:0.8:2 -q)
"$bin" sweep "${grid[@]}" --out one.csv --jobs 1 || fail "one-machine sweep exit $?"
mpi 2 "$bin" sweep "${grid[@]}" --out two.csv || fail "mpirun -n 2 sweep exit $?"
cmp -s one.csv two.csv || fail "mpirun -n 2 output differs: $(diff one.csv two.csv | head)"
[ ! -e two.csv.part ] || fail "journal left after the MPI sweep"
# rank 0 only hands out points (--jobs 0): rank 1 runs them all
mpi 2 "$bin" sweep "${grid[@]/-q/--jobs=0}" --out serve.csv >serve.out || fail "--jobs 0 exit $?"
cmp -s one.csv serve.csv || fail "mpirun -n 2 --jobs 0 output differs"
grep -q "points run per rank: 0 10;" serve.out || fail "--jobs 0: rank 0 ran points: $(cat serve.out)"

mc=(--set duration_s=20 --monte-carlo 9 --dist Q_in_W=normal:10000:800 --dist K_I=lognormal:-3.7:0.2
  --lhs --seed 11 -q)
"$bin" sweep "${mc[@]}" --out mc1.csv --jobs 2 || fail "one-machine mc exit $?"
mpi 2 "$bin" sweep "${mc[@]}" --out mc2.csv || fail "mpirun -n 2 mc exit $?"
cmp -s mc1.csv mc2.csv || fail "mpirun -n 2 Monte Carlo differs"

# bad input: exit 2 from every rank, one message (rank 0's)
mpi 2 "$bin" sweep --vary Q_inW=1:2:3 --out bad.csv 2>bad.err
rc=$?
[ $rc -eq 2 ] || fail "bad input under mpirun: expected exit 2, got $rc"
[ "$(grep -c "unknown key" bad.err)" -eq 1 ] || fail "expected one error line: $(cat bad.err)"

# kill -9 rank 1 while it runs; resume under mpirun
long=(--set duration_s=200 --vary Q_in_W=8000:12000:12 -q)
"$bin" sweep "${long[@]}" --out full.csv --jobs 1 || fail "full sweep exit $?"
timeout 120 mpirun -n 2 --oversubscribe --allow-run-as-root "$bin" sweep "${long[@]}" --out k.csv \
  >/dev/null 2>&1 &
mpid=$!
victim=
for _ in $(seq 1 400); do
  if [ -z "$victim" ]; then
    for p in $(pgrep -f "$bin sweep" || true); do
      tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1 && victim=$p
    done
  fi
  [ -n "$victim" ] && [ -e k.csv.part ] && [ "$(wc -l <k.csv.part)" -ge 4 ] && break
  sleep 0.05
done
[ -n "$victim" ] || fail "rank 1 not found"
kill -9 "$victim" 2>/dev/null
wait $mpid 2>/dev/null
[ -e k.csv ] && fail "the killed MPI sweep wrote the final output"
[ -e k.csv.part ] || fail "no journal after the kill"
kept=$(($(wc -l <k.csv.part) - 1))
[ $kept -lt 12 ] || fail "all points were done before the kill: the test proves nothing"
mpi 2 "$bin" sweep "${long[@]/-q/--resume}" --out k.csv >k.out 2>&1 || fail "resume exit $?: $(cat k.out)"
cmp -s full.csv k.csv || fail "MPI sweep resumed after kill -9 differs: $(diff full.csv k.csv | head)"
ran=$(sed -n 's/.*12 points (\([0-9]*\) run now.*/\1/p' k.out)
[ "$ran" = $((12 - kept)) ] || fail "resume ran '$ran' points, expected $((12 - kept)) ($kept kept)"
echo PASS
