# Sourced by bench/http_open.sh and bench/copc_open.sh, which set pcvr, runs, work and here:
# writes a two-sample trace, serves WORK/serve with bench/range_server.py (127.0.0.1, a port the
# OS picks; base, served) and defines `measure NAME SOURCE SIZE`, which prints the median wall
# time of RUNS whole `pcvr replay SOURCE --frames 1 --no-images`, the bytes the server sent for
# the last (a URL's; "-" for a file) and the 1-minute load average.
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
  printf '%-36s first frame %6.3f s (median of %d) | bytes fetched %s of %s | load %s\n' \
    "$name" "$median" "$runs" "$fetched" "$size" "$(cut -d' ' -f1 /proc/loadavg)"
}

