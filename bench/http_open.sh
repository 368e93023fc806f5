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
cat >"$work/trace.json" <<'JSON'
{"format": "pcvr-trace", "version": 1, "samples": [
 {"t_ns": 0, "head": {"position": [0, 1.7, 0], "orientation": [1, 0, 0, 0]}},
 {"t_ns": 30000000, "head": {"position": [0.3, 1.7, -0.5], "orientation": [1, 0, 0, 0]}}]}
JSON

coproc SERVER { exec python3 "$here/range_server.py" "$work/serve"; }
trap 'kill "$SERVER_PID" 2>/dev/null || true' EXIT
read -r port <&"${SERVER[0]}"
base="http://127.0.0.1:$port"
served() { curl -s "$base/__bytes"; }

# One case: median wall seconds of RUNS replays, bytes served by the last, load average.
measure() {
  local name="$1" source="$2" size="$3" times=() before after
  for _ in $(seq "$runs"); do
    before="$(served)"
    local t0 t1
    t0="$(date +%s.%N)"
    "$pcvr" replay "$source" --trace "$work/trace.json" --out "$work/out" --frames 1 \
      --no-images >/dev/null 2>"$work/replay.log" || { cat "$work/replay.log"; exit 1; }
    t1="$(date +%s.%N)"
    after="$(served)"
    times+=("$(echo "$t1 - $t0" | bc -l)")
  done
  local median
  median="$(printf '%s\n' "${times[@]}" | sort -g | sed -n "$(((runs + 1) / 2))p")"
  local fetched="$((after - before))"
  case "$source" in http*) ;; *) fetched="-" ;; esac
  printf '%-30s first frame %6.3f s (median of %d) | bytes fetched %s of %s | load %s\n' \
    "$name" "$median" "$runs" "$fetched" "$size" "$(cut -d' ' -f1 /proc/loadavg)"
}

copc_size="$(stat -L -c %s "$work/serve/colour.copc.laz")"
store_size="$(stat -L -c %s "$store")"
measure "COPC 1065 pts, local" "$data/laz/1.2-with-color.copc.laz" "$copc_size"
measure "COPC 1065 pts, HTTP" "$base/colour.copc.laz" "$copc_size"
measure "store $points pts, local" "$store" "$store_size"
measure "store $points pts, HTTP" "$base/aerial.pcvr" "$store_size"
