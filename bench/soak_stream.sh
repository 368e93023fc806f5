#!/bin/bash
# The long streaming soak (not in CI): a generated store of POINTS points (`pcvr gen aerial`, seed
# 7, then `pcvr build --node-points NODE_POINTS`), flown over for SECONDS of trace time at 90 Hz (the Vive's refresh, so
# SECONDS x 90 frames) by a generated trace: joystick flying at SPEED m/s around a circle of 0.35
# of the store's width about its centre, 60 m above its top, the head looking 30 degrees down,
# one lap every 2 pi R / SPEED seconds. Images off. Run with nice 19, locally and through
# bench/range_server.py (127.0.0.1, with --faults: every 97th range request answers 503 and
# every 89th drops its connection mid-body, both retried by pcvr), both at once (MODE both,
# the default) or one (MODE local or http).
#
# Each run's RSS (VmRSS, VmHWM of /proc/PID/status) is sampled every second into
# WORK/MODE/rss.csv; frames.csv and poses.csv are the replay's. The summary prints per run: the
# frames and wall time, peak RSS, RSS at the first minute and the largest after it (growth),
# the median, 95th percentile and largest frame CPU and GPU times, the streamer's and pool's
# bounds (the session's log line), and what the log says of nodes left out or damaged; then
# whether the two runs' poses.csv (every frame's head, rig and controllers) and per-frame points
# and nodes are equal: the HTTP run streams with delays (and retried faults), the local one
# does not, so equal poses and frames say streaming changes neither.
#
#   nice -n 19 bench/soak_stream.sh build/pcvr [SECONDS=3600] [MODE=both] [POINTS=100000000]
#                                   [WORK=/tmp/pcvr_soak]
#   env: SPEED (100 m/s), BUDGET (points per frame, fixed: 100000), RES (hmd.resolution_scale,
#   0.2), NODE_POINTS (1024), KEEP=1 keeps WORK's LAS and store (else both are removed at the
#   end: 5.4 GB)
#
# llvmpipe draws a few million points a second, so the budget is a twentieth of a GPU's 2 M;
# nodes of 1024 points (the store default's sixteenth) keep a frame's node count near a GPU
# frame's (about 100 nodes against 122 of 16384 at 2 M), and so the churn of the streamer's
# cache and the GPU pool per frame.
set -euo pipefail
pcvr="$(realpath "$1")"
seconds="${2:-3600}"
mode="${3:-both}"
points="${4:-100000000}"
work="$(mkdir -p "${5:-/tmp/pcvr_soak}" && realpath "${5:-/tmp/pcvr_soak}")"
speed="${SPEED:-100}"
nodePoints="${NODE_POINTS:-1024}"
budget="${BUDGET:-100000}"
res="${RES:-0.2}"
here="$(cd "$(dirname "$0")" && pwd)"
frames=$((seconds * 90))

las="$work/aerial_${points}.las"
store="$work/serve/aerial_${points}_k${nodePoints}.pcvr"
mkdir -p "$work/serve"
if [ ! -f "$store" ]; then
  [ -f "$las" ] || "$pcvr" --quiet gen aerial --points "$points" --seed 7 -o "$las"
  "$pcvr" build "$las" -o "$store" --node-points "$nodePoints" --max-memory 2G --quiet
fi

# The trace and the two scenes, from the store's bounds.
"$pcvr" info "$store" --json >"$work/info.json"
python3 - "$work" "$seconds" "$speed" "$budget" "$res" "$store" <<'PY'
import json, math, sys
work, seconds, speed, budget, res, store = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5]), sys.argv[6]
b = json.load(open(f"{work}/info.json"))["bounds"]
width = max(b["max"][0] - b["min"][0], b["max"][1] - b["min"][1])
radius = 0.35 * width
cx, cy = (b["min"][0] + b["max"][0]) / 2, (b["min"][1] + b["max"][1]) / 2

def quat(yaw, pitch):  # yaw about tracking +Y, then pitch about the local x axis; [w, x, y, z]
    cy_, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return [cy_ * cp, cy_ * sp, sy * cp, -sy * sp]

# Clockwise seen from above (yaw decreasing), starting at the circle's west point heading north:
# the circle's centre is the store's.
lap = 2 * math.pi * radius / speed
samples = []
for t in range(seconds + 1):
    yaw = -2 * math.pi * t / lap
    samples.append({"t_ns": t * 1_000_000_000,
                    "head": {"position": [0, 1.7, 0], "orientation": quat(yaw, math.radians(-30))},
                    "right": {"position": [0.2, 1.2, -0.3], "orientation": quat(yaw, 0.0),
                              "trigger": 1.0, "axis": [0, 0], "axis_touched": False}})
json.dump({"format": "pcvr-trace", "version": 1, "profile": "vive",
           "description": f"soak: {seconds} s flying at {speed} m/s around a circle of {radius:.0f} m",
           "samples": samples}, open(f"{work}/trace.json", "w"))
for name, path in (("local", store), ("http", "URL/" + store.split("/")[-1])):
    scene = {"format": "pcvr-scene", "version": 1, "clouds": [{"path": path}],
             "start": {"position": [cx - radius, cy, b["max"][2] + 60], "heading_deg": 0},
             "hmd": {"profile": "vive", "resolution_scale": res},
             "render": {"primitive": "square", "point_size_px": 1, "hidden_area": False},
             "locomotion": {"technique": "flying", "fly_speed_mps": speed},
             "budget": {"points": budget, "mode": "fixed"}}
    json.dump(scene, open(f"{work}/scene_{name}.json", "w"), indent=1)
print(f"trace: {seconds} s, {seconds * 90} frames at 90 Hz; circle radius {radius:.0f} m of a "
      f"{width:.0f} m store, a lap every {lap:.0f} s of trace")
PY

coproc SERVER { exec python3 "$here/range_server.py" "$work/serve" --faults; }
trap 'kill "$SERVER_PID" 2>/dev/null || true; [ "${KEEP:-0}" = 1 ] || rm -f "$las" "$store"' EXIT
read -r port <&"${SERVER[0]}"
sed -i "s|\"URL/|\"http://127.0.0.1:$port/|" "$work/scene_http.json"

# One run in the background: replay, and the RSS sampler beside it; its pid joins pids.
pids=()
start_run() {
  local name="$1" dir="$work/$1"
  rm -rf "$dir" && mkdir -p "$dir"
  "$pcvr" replay "$work/scene_$name.json" --trace "$work/trace.json" --out "$dir" \
    --frames "$frames" --no-images >"$dir/replay.out" 2>"$dir/replay.log" &
  local pid=$!
  pids+=("$pid")
  (
    t0="$(date +%s.%N)"
    echo "wall_s,rss_kib,hwm_kib" >"$dir/rss.csv"
    while [ -r "/proc/$pid/status" ]; do
      rss="$(awk '/^VmRSS:/ {r=$2} /^VmHWM:/ {h=$2} END {if (r) print r "," h}' \
        "/proc/$pid/status" 2>/dev/null || true)"
      [ -n "$rss" ] && echo "$(echo "$(date +%s.%N) - $t0" | bc -l),$rss" >>"$dir/rss.csv"
      sleep 1
    done
  ) >/dev/null 2>&1 &
}

case "$mode" in
  both) start_run local && start_run http ;;
  local | http) start_run "$mode" ;;
  *) echo "MODE must be both, local or http" >&2; exit 2 ;;
esac
status=0
for pid in "${pids[@]}"; do wait "$pid" || status=$?; done
echo "bytes served over HTTP: $(curl -s "http://127.0.0.1:$port/__bytes"); faults injected: $(curl -s "http://127.0.0.1:$port/__faults")"
python3 "$here/soak_summary.py" "$work" "$mode"
exit "$status"
