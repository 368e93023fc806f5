#!/bin/bash
# What opening a file's CRS costs a whole process: CPU ms (user + sys, mean of 20 runs) and peak
# resident KB of `pcvr info --json FILE` on the shared files, for each pcvr binary given (e.g.
# main's and a branch's), interleaved so that both see the same machine load.
#
#   bench/crs_open.sh /work/main/build/pcvr build/pcvr
set -euo pipefail
data="$(cd "$(dirname "$0")/../../shared/data" && pwd)"
runs=20
cases=("--help")
for f in las/1.2-with-color.las las/autzen_trim_7.las las/epsg_4326.las las/mvk-thin.las \
         las/test1_4.las laz/1.2-with-color.copc.laz laz/autzen_trim.laz e57/bunnyDouble.e57; do
  cases+=("info --json $data/$f")
done
t="$(mktemp)"
trap 'rm -f "$t"' EXIT
for c in "${cases[@]}"; do
  line="${c#info --json $data/}"
  for b in "$@"; do
    total=0
    for _ in $(seq $runs); do
      # shellcheck disable=SC2086
      /usr/bin/time -o "$t" -f "%U %S %M" "$b" $c >/dev/null 2>&1
      read -r u s m < <(tail -1 "$t")
      total=$(echo "$total + $u + $s" | bc -l)
    done
    line="$line | $(printf '%.1f' "$(echo "$total / $runs * 1000" | bc -l)") ms, $m KB"
  done
  echo "$line"
done
