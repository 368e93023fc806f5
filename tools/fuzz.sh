#!/usr/bin/env bash
# The libFuzzer harnesses of tests/fuzz (one per reader and file format) under ASan + UBSan, built
# with clang into build-fuzz/ and seeded from ../shared/data, scenes/ and tests/fuzz/seeds/.
#
#   tools/fuzz.sh                     every harness for 300 s (a longer local run)
#   tools/fuzz.sh --time 3600 e57     one harness for an hour
#   tools/fuzz.sh --ci                every harness for 20 s (what CI runs)
#
# Each harness first runs its regression inputs (tests/fuzz/regressions/NAME/: inputs that once
# crashed), then fuzzes. The corpus it grows is kept in build-fuzz/corpus/NAME for the next run;
# a crash stops the run with the input in build-fuzz/artifacts/ (copy it into
# tests/fuzz/regressions/NAME/ with the fix, and add a test beside the reader's).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh

seconds=300
names=()
while [ $# -gt 0 ]; do
  case "$1" in
    --ci) seconds=20 ;;
    --time) seconds="$2"; shift ;;
    *) names+=("$1") ;;
  esac
  shift
done
all=(las laz ply text e57 store copc ept trace scene mesh)
[ ${#names[@]} -eq 0 ] && names=("${all[@]}")

build=build-fuzz
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DPCVR_FUZZ=ON -DPCVR_BUILD_TESTS=OFF -DPCVR_BUILD_BENCH=OFF >/dev/null
fi
cmake --build "$build" --target pcvr_fuzzers -j "$(nproc)"

data=../shared/data
seeds="$build/seeds"
rm -rf "$seeds"
mkdir -p "$seeds"/{las,laz,ply,text,e57,store,copc,ept,trace,scene,mesh} "$build/artifacts"
cp "$data"/las/*.las "$seeds/las/"
cp "$data"/laz/*.laz "$seeds/laz/"
cp "$data"/laz/*.copc.laz tests/cloud/data/*.copc.laz "$seeds/copc/"
cp "$data"/ply/*.ply "$data"/derived/*.ply "$seeds/ply/"
cp "$data"/e57/*.e57 "$seeds/e57/"
# fuzz_text reads its first byte as the extension: 0 .pts, 1 .ptx, 2 .xyz, 3 .csv, 4 .txt.
for f in "$data"/ascii/*; do
  case "$f" in
    *.pts) b='\x00' ;; *.ptx) b='\x01' ;; *.xyz) b='\x02' ;; *.csv) b='\x03' ;; *) b='\x04' ;;
  esac
  { printf "$b"; cat "$f"; } > "$seeds/text/$(basename "$f")"
done
"$build/tests/fuzz/make_fuzz_seeds" "$data" "$seeds/store"
cp scenes/traces/*.json tests/fuzz/seeds/trace/* "$seeds/trace/"
cp scenes/*.json tests/fuzz/seeds/scene/* "$seeds/scene/"
cp tests/fuzz/seeds/mesh/* "$seeds/mesh/"
cp tests/fuzz/seeds/ept/* "$seeds/ept/"

# Readers' own leaks are bugs too: LeakSanitizer stays on.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
for name in "${names[@]}"; do
  bin="$build/tests/fuzz/fuzz_$name"
  case "$name" in
    las|laz|ply|e57|store|copc|ept) max_len=262144 ;;
    *) max_len=65536 ;;
  esac
  regressions="tests/fuzz/regressions/$name"
  if compgen -G "$regressions/*" >/dev/null; then
    echo "fuzz $name: regression inputs"
    "$bin" "$regressions"/* >"$build/fuzz_$name.regressions.log" 2>&1 ||
      { tail -40 "$build/fuzz_$name.regressions.log"; exit 1; }
  fi
  corpus="$build/corpus/$name"
  mkdir -p "$corpus"
  echo "fuzz $name: ${seconds} s"
  if ! "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2560 -max_len="$max_len" \
    -artifact_prefix="$build/artifacts/$name-" -print_final_stats=1 "$corpus" "$seeds/$name" \
    >"$build/fuzz_$name.log" 2>&1; then
    tail -60 "$build/fuzz_$name.log"
    echo "fuzz $name: FAILED; the input is in $build/artifacts/ (log: $build/fuzz_$name.log)" >&2
    exit 1
  fi
  grep -E "stat::number_of_executed_units|stat::new_units_added" "$build/fuzz_$name.log" |
    tr '\n' ' ' | sed "s/^/fuzz $name: /"
  echo
done
