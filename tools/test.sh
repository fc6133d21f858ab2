#!/usr/bin/env bash
# Builds hydrotherm with warnings as errors and runs the tests (ctest).
#   tools/test.sh             the normal build in build/, every test but the
#                             ones labelled slow (a developer's quick run)
#   tools/test.sh --all       every test, the slow ones too (CI, the README)
#   tools/test.sh --sanitize  AddressSanitizer + UndefinedBehaviorSanitizer in
#                             build-asan/ (with --all: every test)
#   tools/test.sh --fuzz      the libFuzzer targets of fuzz/ (clang) in build-fuzz/,
#                             each for FUZZ_SECONDS (default 60) seconds
set -euo pipefail
cd "$(dirname "$0")/.."
all=0
sanitize=0
for a in "$@"; do
  case "$a" in
    --all) all=1 ;;
    --sanitize) sanitize=1 ;;
    --fuzz)
      cmake -S fuzz -B build-fuzz -DCMAKE_C_COMPILER="${CC_FUZZ:-clang}"
      cmake --build build-fuzz -j2
      exec bash fuzz/run.sh build-fuzz -max_total_time="${FUZZ_SECONDS:-60}" ;;
    *) echo "tools/test.sh: unknown option '$a': expected --all, --sanitize or --fuzz" >&2; exit 2 ;;
  esac
done
dir=build
opts=(-DHT_WERROR=ON)
if [ "$sanitize" = 1 ]; then
  dir=build-asan
  # -Werror is the normal build's gate; -O0 with sanitizers warns differently
  opts=(-DHT_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug)
  # Simbody's and libmodbus' own allocations are not ours to fix
  export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
fi
select=()
[ "$all" = 1 ] || select=(-LE slow)
cmake -S . -B "$dir" "${opts[@]}"
cmake --build "$dir" -j"$(nproc)"
# one more test than cores: a test that waits in real time (the bench's
# Modbus and real-time tests) leaves its core to another (README: the suite's
# times at -j2, -j3 and -j4)
jobs=$(($(nproc) + 1))
ctest --test-dir "$dir" --output-on-failure -j"$jobs" --timeout 900 "${select[@]}"
