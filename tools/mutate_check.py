#!/usr/bin/env python3
"""Hostile-input loop (local, not CI): mutated copies of every point cloud file in ../shared/data
through `pcvr info --json` (and every 8th through `pcvr build`). Counts accepted files, clean
rejections (exit 2 with `pcvr: FILE...` on stderr and nothing on stdout), other exits, crashes
(signals, exit 134/139) and hangs; prints one summary line and each failure. Exits 1 on any crash,
hang, exit code other than 0/2, invalid JSON, or unnamed rejection.

    tools/mutate_check.py --pcvr build/pcvr [--per-file 100] [--seed 1] [--jobs 2] [--work /tmp/pcvr-mutate]
"""
import argparse
import concurrent.futures
import json
import os
import random
import shutil
import subprocess
import sys
import time

SKIP_DIRS = {"licenses"}
SKIP_FILES = {"SOURCES.md"}


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One of: flipped bytes, a truncation, inserted or deleted bytes, a header number changed to
    an extreme value, a duplicated block, or an empty file."""
    b = bytearray(data)
    kind = rng.randrange(8)
    head = min(len(b), 512) or 1
    if kind == 0 and b:  # flip a few bytes, mostly in the header
        for _ in range(rng.randint(1, 8)):
            i = rng.randrange(head if rng.random() < 0.7 else len(b))
            b[i] ^= 1 << rng.randrange(8)
    elif kind == 1:  # truncate
        b = b[: rng.randrange(len(b) + 1)]
    elif kind == 2:  # insert random bytes
        i = rng.randrange(len(b) + 1)
        b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
    elif kind == 3 and b:  # delete a span
        i = rng.randrange(len(b))
        del b[i : i + rng.randint(1, 64)]
    elif kind == 4 and len(b) >= 8:  # an extreme little-endian number in the header
        i = rng.randrange(max(1, min(len(b), 400) - 8))
        v = rng.choice([0, 1, 0xFFFFFFFF, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFFFFFFFFFF])
        width = rng.choice([2, 4, 8])
        b[i : i + width] = (v & ((1 << (8 * width)) - 1)).to_bytes(width, "little")
    elif kind == 5:  # text: replace one token by an extreme number
        text = bytes(b)
        tokens = [t for t in text[:4096].split() if t]
        if tokens:
            t = rng.choice(tokens)
            r = rng.choice([b"1e308", b"-1e308", b"nan", b"inf", b"-1", b"18446744073709551616",
                            b"\x80", b"1e-320", b"999999999999"])
            b = bytearray(text.replace(t, r, 1))
    elif kind == 6 and b:  # duplicate a block
        i = rng.randrange(len(b))
        b[i:i] = b[i : i + rng.randint(1, 4096)]
    elif kind == 7:
        b = bytearray() if rng.random() < 0.1 else b
    return bytes(b)


def run(cmd, timeout):
    start = time.monotonic()
    try:
        p = subprocess.run(cmd, capture_output=True, timeout=timeout)
        return p.returncode, p.stdout, p.stderr, time.monotonic() - start
    except subprocess.TimeoutExpired:
        return None, b"", b"", time.monotonic() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pcvr", required=True)
    ap.add_argument("--data", default=os.path.join(os.path.dirname(__file__), "..", "..",
                                                   "shared", "data"))
    ap.add_argument("--per-file", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--work", default="/tmp/pcvr-mutate")
    ap.add_argument("--timeout", type=float, default=20.0)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()

    sources = []
    for root, dirs, files in os.walk(args.data):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS)
        for f in sorted(files):
            if f not in SKIP_FILES:
                sources.append(os.path.join(root, f))
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    rng = random.Random(args.seed)
    counts = {"files": 0, "accepted": 0, "rejected": 0, "other": 0, "crash": 0, "hang": 0,
              "builds": 0}
    failures = []
    kept = args.work.rstrip("/") + "-failures"
    shutil.rmtree(kept, ignore_errors=True)
    t0 = time.monotonic()
    jobs = []
    for src in sources:
        data = open(src, "rb").read()
        ext = os.path.splitext(src)[1]
        for k in range(args.per_file):
            name = os.path.join(args.work, f"{os.path.basename(src)}.{k}{ext}")
            jobs.append((name, mutate(data, rng), k))

    def check(job):
        name, data, k = job
        local = {key: 0 for key in counts}
        bad = []
        with open(name, "wb") as out:
            out.write(data)
        local["files"] += 1
        cmds = [[args.pcvr, "info", "--json", name]]
        if k % 8 == 0:
            cmds.append([args.pcvr, "--quiet", "build", name, "-o", name + ".pcvr",
                         "--max-memory", "64M"])
        for cmd in cmds:
            info = cmd[1] == "info"
            if not info:
                local["builds"] += 1
            code, out, err, _ = run(cmd, args.timeout)
            if code is None:
                local["hang"] += 1
                bad.append(f"hang: {cmd}")
            elif code < 0 or code in (134, 136, 139):
                local["crash"] += 1
                bad.append(f"crash {code}: {cmd} {err[-300:]!r}")
            elif code == 0:
                if info:
                    local["accepted"] += 1
                    try:
                        json.loads(out.decode("utf-8"))
                    except (UnicodeDecodeError, ValueError) as e:
                        bad.append(f"invalid JSON: {cmd} {e}")
            elif code == 2:
                if info:
                    local["rejected"] += 1
                if not err.startswith(b"pcvr: ") or out.strip():
                    bad.append(f"unnamed rejection: {cmd} {err[:300]!r}")
                if not info and os.path.exists(name + ".pcvr"):
                    bad.append(f"partial store left: {cmd}")
            else:
                local["other"] += 1
                bad.append(f"exit {code}: {cmd} {err[-300:]!r}")
        if bad:
            os.makedirs(kept, exist_ok=True)
            shutil.copy(name, kept)
        for leftover in (name, name + ".pcvr"):
            if os.path.exists(leftover):
                os.remove(leftover)
        return local, bad

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for local, bad in pool.map(check, jobs):
            for key in counts:
                counts[key] += local[key]
            failures.extend(bad)
    elapsed = time.monotonic() - t0
    print(f"mutate_check: {counts['files']} mutated files from {len(sources)} sources, "
          f"{counts['accepted']} accepted, {counts['rejected']} clean rejections, "
          f"{counts['other']} other exits, {counts['crash']} crashes, {counts['hang']} hangs; "
          f"{counts['builds']} builds; {elapsed:.0f} s")
    for f in failures[:50]:
        print("  " + f)
    if failures:
        print(f"  failing files kept in {kept}")
    shutil.rmtree(args.work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
