#!/bin/bash
# COPC written by pcvr, opened in place against built into a store first: a POINTS-point
# `pcvr gen aerial` scan (seed 1) written once as COPC (`pcvr build ... -o X.copc.laz`) and as a
# store; then time to first frame (the wall time of a whole `pcvr replay SOURCE --frames 1
# --no-images`, median of RUNS) and bytes fetched, for the COPC locally and over HTTP from
# bench/range_server.py (127.0.0.1), against the COPC built into a store (`pcvr build X.copc.laz
# -o Y.pcvr`, timed once) then replayed. Also the build times of COPC and store from the LAS
# (all three builds under --max-memory 1G). The
# 1-minute load average is printed beside each figure.
#
#   bench/copc_open.sh build/pcvr [POINTS=10000000] [RUNS=5] [WORK=build/bench_copc]
set -euo pipefail
pcvr="$(realpath "$1")"
points="${2:-10000000}"
runs="${3:-5}"
work="$(mkdir -p "${4:-build/bench_copc}" && realpath "${4:-build/bench_copc}")"
here="$(cd "$(dirname "$0")" && pwd)"
load() { cut -d' ' -f1 /proc/loadavg; }
seconds() { local t0 t1; t0="$(date +%s.%N)"; "$@" >/dev/null 2>"$work/cmd.log" || { cat "$work/cmd.log"; exit 1; }; t1="$(date +%s.%N)"; echo "$t1 - $t0" | bc -l; }

las="$work/aerial_${points}.las"
copc="$work/serve/aerial_${points}.copc.laz"
mkdir -p "$work/serve"
[ -f "$las" ] || "$pcvr" gen aerial --points "$points" --seed 1 -o "$las" >/dev/null 2>&1
rm -f "$copc" "$work/direct.pcvr" "$work/from_copc.pcvr"
t="$(seconds "$pcvr" build "$las" -o "$copc" --max-memory 1G --quiet)"
printf '%-36s %7.2f s | %s bytes | load %s\n' "build COPC from LAS" "$t" "$(stat -c %s "$copc")" "$(load)"
t="$(seconds "$pcvr" build "$las" -o "$work/direct.pcvr" --max-memory 1G --quiet)"
printf '%-36s %7.2f s | %s bytes | load %s\n' "build store from LAS" "$t" "$(stat -c %s "$work/direct.pcvr")" "$(load)"
t="$(seconds "$pcvr" build "$copc" -o "$work/from_copc.pcvr" --max-memory 1G --quiet)"
build_from_copc="$t"
printf '%-36s %7.2f s | %s bytes | load %s\n' "build store from the COPC" "$t" "$(stat -c %s "$work/from_copc.pcvr")" "$(load)"
ln -sf "$work/from_copc.pcvr" "$work/serve/from_copc.pcvr"

. "$here/first_frame.sh"
copc_size="$(stat -c %s "$copc")"
store_size="$(stat -c %s "$work/from_copc.pcvr")"
measure "COPC $points pts, in place, local" "$copc" "$copc_size"
measure "COPC $points pts, in place, HTTP" "$base/$(basename "$copc")" "$copc_size"
measure "store from the COPC, local" "$work/from_copc.pcvr" "$store_size"
measure "store from the COPC, HTTP" "$base/from_copc.pcvr" "$store_size"
echo "build-then-open adds the store build: $build_from_copc s"
