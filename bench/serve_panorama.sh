#!/bin/bash
# Panorama generation by width and strip count (the thesis's Table 5.7 layout): draw + read ms,
# stitch ms and encoded PNG bytes of `pcvr panorama`, from the log line it writes, median of
# three runs, on the given cloud (default: the shared Autzen scan) from its start eye.
#
#   bench/serve_panorama.sh build/pcvr [CLOUD]
set -euo pipefail
pcvr="$1"
cloud="${2:-$(cd "$(dirname "$0")/../../shared/data" && pwd)/las/autzen_trim.las}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
median() { sort -g | sed -n 2p; }
echo "| panorama | width | strips | views | draw + read ms | stitch ms | PNG bytes |"
echo "|---|---|---|---|---|---|---|"
for width in 1024 2048 4096; do
  for strips in mono 16 32 64; do
    args=(panorama "$cloud" --out "$out" --width "$width")
    [ "$strips" != mono ] && args+=(--stereo --strips "$strips")
    draw=() stitch=() line=""
    for _ in 1 2 3; do
      line="$("$pcvr" "${args[@]}" 2>&1 | grep 'panorama .* drawn in')"
      draw+=("$(sed -E 's/.* drawn in ([0-9.]+) ms.*/\1/' <<<"$line")")
      stitch+=("$(sed -E 's/.* stitched in ([0-9.]+) ms.*/\1/' <<<"$line")")
    done
    views="$(sed -E 's/.*\(([0-9]+) views\).*/\1/' <<<"$line")"
    bytes="$(sed -E 's/.*, ([0-9]+) bytes:.*/\1/' <<<"$line")"
    kind=$([ "$strips" = mono ] && echo mono || echo stereo)
    printf '| %s | %s | %s | %s | %.0f | %.0f | %s |\n' "$kind" "$width" \
      "$([ "$strips" = mono ] && echo - || echo "$strips")" "$views" \
      "$(printf '%s\n' "${draw[@]}" | median)" "$(printf '%s\n' "${stitch[@]}" | median)" "$bytes"
  done
done
