#!/bin/bash
# Time to first frame and bytes fetched for LOD sources opened in place, locally and over HTTP
# from bench/range_server.py (127.0.0.1, a port the OS picks): the shared COPC file, and a store
# of POINTS generated aerial points (made once into WORK). Time to first frame: the wall time of
# a whole `pcvr replay SOURCE --frames 1 --no-images` (open, load, select, stream, draw one
# frame, exit), median of RUNS runs; bytes: what the server sent for one run (local runs read
# the file, so its size is given). The 1-minute load average is printed beside each figure.
#
#   bench/http_open.sh build/pcvr [POINTS=10000000] [RUNS=5] [WORK=build/bench_http]
set -euo pipefail
pcvr="$(realpath "$1")"
points="${2:-10000000}"
runs="${3:-5}"
work="$(mkdir -p "${4:-build/bench_http}" && realpath "${4:-build/bench_http}")"
here="$(cd "$(dirname "$0")" && pwd)"
data="$(cd "$here/../../shared/data" && pwd)"

store="$work/aerial_${points}.pcvr"
if [ ! -f "$store" ]; then
  "$pcvr" gen aerial --points "$points" --seed 1 -o "$work/aerial_${points}.las" >/dev/null 2>&1
  "$pcvr" build "$work/aerial_${points}.las" -o "$store" --quiet 2>/dev/null
  rm -f "$work/aerial_${points}.las"
fi
mkdir -p "$work/serve"
ln -sf "$data/laz/1.2-with-color.copc.laz" "$work/serve/colour.copc.laz"
ln -sf "$store" "$work/serve/aerial.pcvr"
. "$here/first_frame.sh"

copc_size="$(stat -L -c %s "$work/serve/colour.copc.laz")"
store_size="$(stat -L -c %s "$store")"
measure "COPC 1065 pts, local" "$data/laz/1.2-with-color.copc.laz" "$copc_size"
measure "COPC 1065 pts, HTTP" "$base/colour.copc.laz" "$copc_size"
measure "store $points pts, local" "$store" "$store_size"
measure "store $points pts, HTTP" "$base/aerial.pcvr" "$store_size"
