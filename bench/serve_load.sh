#!/bin/bash
# pcvr serve under load on loopback: CLIENTS concurrent clients (default 8) each ask for ROUNDS
# (default 4) mono panoramas of WIDTH (default 1024) at headings no other request asks for (no
# cache hits); prints how many were 200 and 503, the p50 and p95 latency of the 200s, and the
# server's peak resident memory.
#
#   bench/serve_load.sh build/pcvr [CLIENTS] [ROUNDS] [WIDTH] [-- SERVE OPTIONS...]
set -euo pipefail
pcvr="$1"
clients="${2:-8}" rounds="${3:-4}" width="${4:-1024}"
shift $(($# < 4 ? $# : 4))
[ "${1:-}" = "--" ] && shift
cloud="$(cd "$(dirname "$0")/../../shared/data" && pwd)/las/autzen_trim.las"
dir="$(mktemp -d)"
"$pcvr" serve "$cloud" --port 0 "$@" 2>"$dir/log" &
server=$!
trap 'kill $server 2>/dev/null || true; rm -rf "$dir"' EXIT
until grep -q 'serving on' "$dir/log"; do sleep 0.2; done
port="$(grep -o '127.0.0.1:[0-9]*' "$dir/log" | cut -d: -f2)"
for c in $(seq "$clients"); do
  (for r in $(seq "$rounds"); do
     curl -s -o /dev/null -w '%{http_code} %{time_total}\n' \
       "http://127.0.0.1:$port/panorama?width=$width&heading=$c.$r"
   done >"$dir/client$c") &
done
wait $(jobs -p | grep -v "^$server$") 2>/dev/null || true
cat "$dir"/client* >"$dir/all"
ok="$(grep -c '^200 ' "$dir/all" || true)"
busy="$(grep -c '^503 ' "$dir/all" || true)"
pct() { grep '^200 ' "$dir/all" | awk '{print $2 * 1000}' | sort -g |
        awk -v p="$1" '{v[NR]=$1} END {i=int((NR-1)*p/100)+1; printf "%.0f", v[i]}'; }
rss="$(grep VmHWM /proc/$server/status | awk '{print $2}')"
echo "$((clients * rounds)) requests: $ok 200, $busy 503; p50 $(pct 50) ms, p95 $(pct 95) ms; server peak RSS $rss KB"
