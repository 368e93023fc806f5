#!/usr/bin/env python3
"""The summary of bench/soak_stream.sh's runs (WORK/local, WORK/http): per run the frames, peak
RSS, growth after the first minute, frame times, the streamer's and pool's bounds and what the
log says of nodes left out; then whether the runs' poses and per-frame points and nodes agree.

    bench/soak_summary.py WORK MODE
"""
import csv
import os
import re
import statistics
import sys

work, mode = sys.argv[1], sys.argv[2]
runs = ["local", "http"] if mode == "both" else [mode]


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def pct(values, q):
    s = sorted(values)
    return s[min(len(s) - 1, int(q * len(s)))] if s else float("nan")


for name in runs:
    d = os.path.join(work, name)
    rss = rows(os.path.join(d, "rss.csv"))
    log = open(os.path.join(d, "replay.log")).read()
    print(f"== {name}")
    complete = os.path.exists(os.path.join(d, "frames.csv"))
    if not complete:
        # Stopped before its end (frames.csv is written at the end): its poses so far.
        print("no frames.csv: the replay was stopped or failed; its log ends:\n" + log[-600:])
        if not os.path.exists(os.path.join(d, "poses.csv.partial")):
            continue
        frames = rows(os.path.join(d, "poses.csv.partial"))
    else:
        frames = rows(os.path.join(d, "frames.csv"))
    wall = float(rss[-1]["wall_s"]) if rss else 0.0
    mib = [int(r["rss_kib"]) / 1024 for r in rss]
    peak = max(int(r["hwm_kib"]) for r in rss) / 1024
    minute = [m for r, m in zip(rss, mib) if float(r["wall_s"]) >= 60]
    print(f"frames {len(frames)} ({len(frames) / 90:.0f} s of trace at 90 Hz) in {wall:.0f} s of "
          f"wall time ({len(frames) / max(wall, 1):.1f} frames/s)")
    if minute:
        growth = (max(minute) - minute[0]) / minute[0] * 100
        print(f"RSS: peak {peak:.1f} MiB (VmHWM); at the first minute {minute[0]:.1f} MiB, largest "
              f"after it {max(minute):.1f} MiB, last {minute[-1]:.1f} MiB: growth "
              f"{growth:+.2f} % after the first minute")
        # The RAM cache fills over the first lap; the second half of the run is steady state.
        half = [m for r, m in zip(rss, mib) if float(r["wall_s"]) >= wall / 2]
        print(f"RSS over the second half of the run: {half[0]:.1f} MiB at its start, largest "
              f"{max(half):.1f} MiB: growth {(max(half) - half[0]) / half[0] * 100:+.2f} %")
    else:
        print(f"RSS: peak {peak:.1f} MiB (VmHWM); the run was shorter than a minute")
    for col in ("cpu_ms", "gpu_ms") if complete else ():
        v = [float(r[col]) for r in frames]
        print(f"{col}: median {statistics.median(v):.2f}, 95th percentile {pct(v, 0.95):.2f}, "
              f"largest {max(v):.2f}")
    for line in log.splitlines():
        if "RAM cache bound" in line:
            print("bounds: " + line.split("info: ", 1)[-1])
    bad = [l for l in log.splitlines() if re.search(r"left out|damaged|given up|error", l)]
    print(f"log lines of nodes left out or damaged: {len(bad)}")
    for line in bad[:5]:
        print("  " + line)

if mode == "both":
    a, b = (os.path.join(work, n) for n in runs)
    def poses(x):
        for name in ("poses.csv", "poses.csv.partial"):
            if os.path.exists(os.path.join(x, name)):
                # A stopped run's last line may be cut off.
                return [l for l in open(os.path.join(x, name)).read().split("\n")[:-1]]
        return []
    pa, pb = poses(a), poses(b)
    n = min(len(pa), len(pb))
    print(f"poses local and http: {'equal' if pa[:n] == pb[:n] else 'DIFFERENT'} in the "
          f"{n - 1} frames both ran")
    if all(os.path.exists(os.path.join(x, "frames.csv")) for x in (a, b)):
        fa, fb = (rows(os.path.join(x, "frames.csv")) for x in (a, b))
        same = [r["points"] == s["points"] and r["nodes"] == s["nodes"] for r, s in zip(fa, fb)]
        print(f"points and nodes per frame local and http: equal in {sum(same)} of {len(same)} "
              f"frames")
