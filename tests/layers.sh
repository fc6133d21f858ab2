#!/usr/bin/env bash
# layers.sh -- the layers the build enforces.
#   (a) each folder's include path (taken from its CMake target) admits the
#       headers of the folders it may use and refuses those of the folders it
#       may not: a wrong include fails to compile;
#   (b) the shared libraries export exactly the public headers' functions;
#   (c) the physics library (libhydrotherm_core) needs no libyaml, libmodbus
#       or libmatio, and a program built on it alone runs Test 1's plant.
# usage: layers.sh CC CORE_LIB SOURCE_DIR  (and TARGET=INCLUDES pairs in the environment)
set -u
CC=$1
CORE=$2
SRC=$3
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() {
  echo "FAIL: $*"
  exit 1
}
# compiles `#include HEADER` with a target's include path: 0 when it compiles
try() {
  local incs=$1 header=$2 flags=()
  IFS=: read -r -a dirs <<<"$incs"
  for d in "${dirs[@]}"; do flags+=(-I "$d"); done
  printf '#include "%s"\nint ht_layers_probe;\n' "$header" >"$T/p.c"
  "$CC" -std=c11 -fsyntax-only "${flags[@]}" "$T/p.c" 2>/dev/null
}
may() { try "$1" "$3" || fail "$2 may include $3, but its include path does not find it"; }
mayNot() { ! try "$1" "$3" || fail "$2 must not include $3, but its include path finds it"; }

may "$INC_control" control schedule.h
may "$INC_control" control ht_base.h
mayNot "$INC_control" control config.h
mayNot "$INC_control" control rig.h
mayNot "$INC_control" control world_internal.h
mayNot "$INC_control" control results.h
may "$INC_scenario" scenario config.h
mayNot "$INC_scenario" scenario rig.h
mayNot "$INC_scenario" scenario world_internal.h
may "$INC_rig" rig world_internal.h
mayNot "$INC_rig" rig hy_hydraulics.h
mayNot "$INC_output" output config.h
mayNot "$INC_output" output schedule.h
mayNot "$INC_io" io world_internal.h
mayNot "$INC_io" io hy_hydraulics.h
may "$INC_io" io rig.h
may "$INC_studies" studies rig.h
may "$INC_studies" studies world_internal.h
mayNot "$INC_studies" studies hy_hydraulics.h
mayNot "$INC_studies" studies world.hpp
may "$INC_cli" cli hydrotherm/hydrotherm_studies.h
may "$INC_calib" calib ht_yaml.h
may "$INC_calib" calib config.h
mayNot "$INC_calib" calib rig.h
mayNot "$INC_calib" calib world_internal.h
may "$INC_cli" cli hydrotherm/hydrotherm_calib.h
for h in ht_base.h config.h rig.h world_internal.h schedule.h results.h; do mayNot "$INC_cli" cli "$h"; done
# fmu/ (the FMU writer) and fmu/fmi (the FMU's shared object): public headers only
may "$INC_fmu" fmu fmu_internal.h
may "$INC_fmu" fmu hydrotherm/hydrotherm_world.h
may "$INC_fmu" fmu hydrotherm/hydrotherm_control.h
for h in ht_base.h config.h rig.h world_internal.h schedule.h hydrotherm/hydrotherm_bench.h; do mayNot "$INC_fmu" fmu "$h"; done
may "$INC_fmi2" fmi2 fmi2.h
may "$INC_fmi2" fmi2 hydrotherm/hydrotherm_fmu.h
for h in fmu_internal.h ht_base.h config.h world_internal.h hydrotherm/hydrotherm_studies.h; do mayNot "$INC_fmi2" fmi2 "$h"; done
# the public headers: each layer's include path holds only those of the layers
# it may use (plugin/CMakeLists.txt), never the umbrella hydrotherm.h
may "$INC_base" base hydrotherm/hydrotherm_files.h
mayNot "$INC_base" base hydrotherm/hydrotherm_controller.h
may "$INC_control" control hydrotherm/hydrotherm_controller.h
for h in hydrotherm.h hydrotherm_core.h hydrotherm_world.h hydrotherm_config.h hydrotherm_rig.h hydrotherm_bench.h; do
  mayNot "$INC_control" control "hydrotherm/$h"
done
mayNot "$INC_world" world hydrotherm/hydrotherm_config.h
mayNot "$INC_scenario" scenario hydrotherm/hydrotherm_world.h
mayNot "$INC_output" output hydrotherm/hydrotherm_world.h
may "$INC_io" io hydrotherm/hydrotherm_world.h
mayNot "$INC_io" io hydrotherm/hydrotherm_results.h
mayNot "$INC_linear" linear hydrotherm/hydrotherm_bench.h
mayNot "$INC_calib" calib hydrotherm/hydrotherm_rig.h
may "$INC_cli" cli hydrotherm/hydrotherm.h
echo "include paths: each folder sees only what it may use"

# no include cycle: no public header includes the umbrellas (hydrotherm.h
# includes hydrotherm_core.h), and each compiles on its own, in C and C++
for h in "$SRC"/include/hydrotherm/*.h; do
  b=$(basename "$h")
  [ "$b" = hydrotherm.h ] && continue
  grep -q '#include "hydrotherm/hydrotherm.h"' "$h" && fail "$b includes hydrotherm.h"
  [ "$b" != hydrotherm_core.h ] && grep -q '#include "hydrotherm/hydrotherm_core.h"' "$h" && fail "$b includes hydrotherm_core.h"
  printf '#include "hydrotherm/%s"\nint ht_layers_probe;\n' "$b" >"$T/h.c"
  "$CC" -std=c11 -Wall -Wextra -Werror -fsyntax-only -I "$SRC/include" "$T/h.c" || fail "$b does not compile on its own"
  "$CC" -x c++ -std=c++17 -Wall -Wextra -Werror -fsyntax-only -I "$SRC/include" "$T/h.c" || fail "$b does not compile on its own as C++"
done
echo "public headers: no cycle, each compiles on its own"

# the ABI: every ht_ function the shared libraries export is declared in a
# public header (internal ones stay local)
for lib in "$CORE" "$(dirname "$CORE")/libhydrotherm.so"; do
  for sym in $(nm -D --defined-only "$lib" | awk '$2 == "T" && $3 ~ /^ht_/ {print $3}'); do
    grep -qE "[^a-zA-Z0-9_]$sym[[:space:]]*\(" "$SRC"/include/hydrotherm/*.h ||
      fail "$(basename "$lib") exports $sym, which no public header declares"
  done
done
n=$(nm -D --defined-only "$(dirname "$CORE")/libhydrotherm.so" | awk '$2 == "T" && $3 ~ /^ht_/' | wc -l)
[ "$n" -ge 90 ] || fail "libhydrotherm exports only $n ht_ functions"
for internal in ht_format_error ht_schedule_value ht_world_eval_ ht_bench_controller_params; do
  nm -D --defined-only "$(dirname "$CORE")/libhydrotherm.so" | grep -qw "$internal" && fail "internal $internal is exported"
done
echo "ABI: the $n exported ht_ functions of libhydrotherm are the public headers' own"

# hydrotherm_core.h declares what libhydrotherm_core provides
core_h=$("$CC" -E -P -I "$SRC/include" -x c - <<<'#include <hydrotherm/hydrotherm_core.h>' 2>/dev/null |
  grep -oE '[^a-zA-Z0-9_]ht_[a-z0-9_]+[[:space:]]*\(' | grep -oE 'ht_[a-z0-9_]+' | sort -u)
[ -n "$core_h" ] || fail "hydrotherm_core.h declares nothing"
for sym in $core_h; do
  nm -D --defined-only "$CORE" | awk '{print $3}' | grep -qx "$sym" || fail "hydrotherm_core.h declares $sym, which libhydrotherm_core does not export"
done
echo "hydrotherm_core.h: its $(wc -w <<<"$core_h") functions are libhydrotherm_core's"

needed=$(readelf -d "$CORE" | grep NEEDED)
for lib in libyaml libmodbus libmatio; do
  grep -q "$lib" <<<"$needed" && fail "libhydrotherm_core needs $lib"
done
# a physics-only program: thesis bench from the built-in parameters, 60 s
cat >"$T/phys.c" <<'C'
#include <hydrotherm/hydrotherm_core.h>
#include <stdio.h>
int main(void) {
  ht_config* c = ht_config_create();
  ht_world* w = ht_world_create();
  double T = 0, rpm = 0;
  if (ht_bench_build(w, c, NULL) || ht_world_init(w, NULL) || ht_world_run(w, 60.0, NULL, NULL)) return 1;
  ht_world_get(w, "T_engine_K", &T);
  ht_world_get(w, "pump_rpm", &rpm);
  printf("%.3f %.2f\n", T, rpm);
  ht_world_free(&w);
  ht_config_free(&c);
  return 0;
}
C
dir=$(dirname "$CORE")
"$CC" -std=c11 ${HT_EXAMPLE_CFLAGS:-} -I "$SRC/include" -o "$T/phys" "$T/phys.c" -L "$dir" -lhydrotherm_core \
  -Wl,-rpath,"$dir" || fail "a program on libhydrotherm_core alone does not build"
out=$("$T/phys") || fail "the physics-only program failed"
for lib in libyaml libmodbus libmatio; do
  ldd "$T/phys" | grep -q "$lib" && fail "the physics-only program loads $lib"
done
read -r T_e rpm <<<"$out"
# 60 s of warm-up: the engine above its 304.5 K start, the pump at its 315 rpm floor
awk -v t="$T_e" -v r="$rpm" 'BEGIN { exit !(t > 305 && t < 322 && r > 311 && r < 319) }' ||
  fail "the physics-only program's plant: T_engine $T_e K, pump $rpm rpm"
echo "libhydrotherm_core: no libyaml, libmodbus, libmatio; a program on it alone: T_engine $T_e K, pump $rpm rpm at 60 s"
echo PASS
