#!/usr/bin/env bash
# pcvr build against PotreeConverter 2 on the same freshly generated input, side by side:
#   bench/build_vs_potree.sh PCVR POTREECONVERTER [POINTS...] [-- RUNS]
#   e.g. bench/build_vs_potree.sh build/pcvr ~/peers/PotreeConverter/build/PotreeConverter 20000000 100000000 -- 4
#
# PotreeConverter is never part of this project: build it outside the tree from its public source
# (github.com/potree/PotreeConverter; Debian's libtbb-dev; cmake -DCMAKE_BUILD_TYPE=Release).
#
# For each size the input is generated once (`pcvr gen aerial --points N --seed 3`, so it is in
# the page cache as a just-made scan is), then the two builders run RUNS times each, alternating
# and swapping which goes first every round; every run is a fresh process writing a fresh output
# (the previous one deleted and synced away first). Each run is measured from outside by GNU time
# (/usr/bin/time -v): wall, user and system time, cores busy ((user + sys) / wall) and peak RSS; the
# 1-minute load average before each run is printed beside it. The table gives the medians and the
# ratio PotreeConverter / pcvr of the median wall times. pcvr builds with --max-memory 1G;
# PotreeConverter with -m random (its fastest sampling).
set -euo pipefail

if [[ $# -lt 2 ]]; then
    sed -n 2,4p "$0" >&2
    exit 2
fi
pcvr=$(realpath "$1")
potree=$(realpath "$2")
shift 2
sizes=()
runs=4
while [[ $# -gt 0 ]]; do
    if [[ $1 == -- ]]; then
        runs=$2
        shift 2
    else
        sizes+=("$1")
        shift
    fi
done
[[ ${#sizes[@]} -gt 0 ]] || sizes=(20000000)

work=$(mktemp -d "${TMPDIR:-/tmp}/pcvr-vs-potree.XXXXXX")
trap 'rm -rf "$work"' EXIT

# One measured run: prints "wall user sys peak_kib load".
measure() {
    local load
    load=$(cut -d' ' -f1 /proc/loadavg)
    /usr/bin/time -f '%e %U %S %M' -o "$work/time.txt" "$@" >"$work/out.log" 2>&1 || {
        echo "failed: $*" >&2
        tail -5 "$work/out.log" >&2
        exit 1
    }
    echo "$(cat "$work/time.txt") $load"
}

run_pcvr() {
    rm -f "$work/out.pcvr"
    sync
    measure "$pcvr" build "$work/in.las" -o "$work/out.pcvr" --max-memory 1G --quiet
}
run_potree() {
    rm -rf "$work/potree"
    sync
    measure "$potree" "$work/in.las" -o "$work/potree" -m random
}

median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }

summary() {  # file: prints "wall user sys cores peak_mib"
    local f=$1
    local wall user sys peak
    wall=$(awk '{print $1}' "$f" | median)
    user=$(awk '{print $2}' "$f" | median)
    sys=$(awk '{print $3}' "$f" | median)
    peak=$(awk '{print $4}' "$f" | median)
    awk -v w="$wall" -v u="$user" -v s="$sys" -v p="$peak" \
        'BEGIN {printf "%.2f %.2f %.2f %.2f %.0f", w, u, s, (u + s) / w, p / 1024}'
}

echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo); runs per tool: $runs"
rows=()
for n in "${sizes[@]}"; do
    rm -f "$work/in.las"
    "$pcvr" gen aerial --points "$n" --seed 3 -o "$work/in.las" >/dev/null 2>&1
    : >"$work/pcvr.txt"
    : >"$work/potree.txt"
    for ((r = 0; r < runs; ++r)); do
        if ((r % 2 == 0)); then order=(pcvr potree); else order=(potree pcvr); fi
        for tool in "${order[@]}"; do
            line=$("run_$tool")
            echo "$line" >>"$work/$tool.txt"
            read -r w u s m l <<<"$line"
            printf '%-10s %12s points run %d: %6.2f s wall, user %6.2f, sys %5.2f, %4.0f MiB, load %s\n' \
                "$tool" "$n" "$((r + 1))" "$w" "$u" "$s" "$((m / 1024))" "$l"
        done
    done
    read -r pw pu ps pc pm <<<"$(summary "$work/pcvr.txt")"
    read -r qw qu qs qc qm <<<"$(summary "$work/potree.txt")"
    rows+=("$(awk -v n="$n" -v pw="$pw" -v pu="$pu" -v ps="$ps" -v pc="$pc" -v pm="$pm" \
        -v qw="$qw" -v qu="$qu" -v qs="$qs" -v qc="$qc" -v qm="$qm" 'BEGIN {
        printf "| %d | %.2f s (user %.2f, sys %.2f; %.2f cores), %d MiB | %.2f s (user %.2f, sys %.2f; %.2f cores), %d MiB | %.2fx wall, %.2fx CPU |",
            n, pw, pu, ps, pc, pm, qw, qu, qs, qc, qm, qw / pw, (qu + qs) / (pu + ps)}')")
done
echo
echo "| points | pcvr build --max-memory 1G (median) | PotreeConverter -m random (median) | ratio |"
echo "|---|---|---|---|"
printf '%s\n' "${rows[@]}"
