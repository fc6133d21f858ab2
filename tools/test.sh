#!/usr/bin/env bash
# Builds hydrotherm with warnings as errors and runs every test (ctest).
#   tools/test.sh             the normal build in build/ (with a smoke run of
#                             the fuzz targets, ctest fuzz_smoke)
#   tools/test.sh --sanitize  AddressSanitizer + UndefinedBehaviorSanitizer in build-asan/
#   tools/test.sh --fuzz      the libFuzzer targets of fuzz/ (clang) in build-fuzz/,
#                             each for FUZZ_SECONDS (default 60) seconds
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--fuzz" ]; then
  cmake -S fuzz -B build-fuzz -DCMAKE_C_COMPILER="${CC_FUZZ:-clang}"
  cmake --build build-fuzz -j2
  exec bash fuzz/run.sh build-fuzz -max_total_time="${FUZZ_SECONDS:-60}"
fi
dir=build
opts=(-DHT_WERROR=ON)
if [ "${1:-}" = "--sanitize" ]; then
  dir=build-asan
  # -Werror is the normal build's gate; -O0 with sanitizers warns differently
  opts=(-DHT_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug)
  # Simbody's and libmodbus' own allocations are not ours to fix
  export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
fi
cmake -S . -B "$dir" "${opts[@]}"
cmake --build "$dir" -j"$(nproc)"
ctest --test-dir "$dir" --output-on-failure -j2 --timeout 900
