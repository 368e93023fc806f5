#!/usr/bin/env python3
"""Hostile-input loop (local, not CI): mutated copies of every point cloud file in ../shared/data.
Every copy goes through tools/mutate_harness (in process, a forked child per file: what `pcvr info`
reads, and for every 8th a store built and read back); every 10th also through the real command
line, `pcvr info --json` (valid JSON on exit 0; exit 2 with `pcvr: FILE...` and nothing on stdout).
Counts accepted files, clean rejections, other errors, crashes (signals) and hangs; prints one
summary line and each failure; exits 1 on any failure. Failing files are kept in WORK-failures.

    tools/mutate_check.py --pcvr build/pcvr --harness build/mutate_harness [--per-file 150]
                          [--seed 1] [--jobs 2] [--work /tmp/pcvr-mutate]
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
    ap.add_argument("--harness", required=True)
    ap.add_argument("--data", default=os.path.join(os.path.dirname(__file__), "..", "..",
                                                   "shared", "data"))
    ap.add_argument("--per-file", type=int, default=150)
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
              "builds": 0, "cli": 0}
    failures = []
    kept = args.work.rstrip("/") + "-failures"
    shutil.rmtree(kept, ignore_errors=True)
    t0 = time.monotonic()
    names = []
    for src in sources:
        data = open(src, "rb").read()
        ext = os.path.splitext(src)[1]
        for k in range(args.per_file):
            # ".build." in the name asks the harness to build a store from the copy too.
            name = os.path.join(args.work, f"{os.path.basename(src)}.{k}{ext}")
            if k % 8 == 0:
                name = os.path.join(args.work, f"{os.path.basename(src)}.{k}.build{ext}")
            with open(name, "wb") as out:
                out.write(mutate(data, rng))
            names.append(name)
    counts["files"] = len(names)

    # The library, in process: every file.
    chunks = [names[i :: args.jobs] for i in range(args.jobs)]
    procs = [subprocess.Popen([args.harness], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE) for _ in chunks]
    outs = [p.communicate("\n".join(c).encode() + b"\n") for p, c in zip(procs, chunks)]
    for out, _ in outs:
        for line in out.decode().splitlines():
            status, name = line.split(" ", 1)
            if ".build." in os.path.basename(name):
                counts["builds"] += 1
            if status == "ok":
                counts["accepted"] += 1
            elif status == "rejected":
                counts["rejected"] += 1
            elif status == "signal-14":
                counts["hang"] += 1
                failures.append(f"hang: {name}")
            elif status.startswith("signal-"):
                counts["crash"] += 1
                failures.append(f"crash ({status}): {name}")
            else:
                counts["other"] += 1
                failures.append(f"{status}: {name}")

    # The command line: every 10th file.
    def check(name):
        bad = []
        code, out, err, _ = run([args.pcvr, "info", "--json", name], args.timeout)
        if code is None:
            bad.append(f"pcvr info hang: {name}")
        elif code < 0 or code in (134, 136, 139):
            bad.append(f"pcvr info crash {code}: {name} {err[-300:]!r}")
        elif code == 0:
            try:
                json.loads(out.decode("utf-8"))
            except (UnicodeDecodeError, ValueError) as e:
                bad.append(f"pcvr info invalid JSON: {name} {e}")
        elif code == 2:
            # Warnings may come first; the error, last, names the file.
            last = err.rstrip(b"\n").split(b"\n")[-1]
            if not last.startswith(b"pcvr: " + name.encode()) or out.strip():
                bad.append(f"pcvr info unnamed rejection: {name} {err[:300]!r}")
        else:
            bad.append(f"pcvr info exit {code}: {name} {err[-300:]!r}")
        return name, bad

    sample = names[::10]
    counts["cli"] = len(sample)
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for name, bad in pool.map(check, sample):
            failures.extend(bad)
    for f in failures:
        name = f.split(": ", 1)[1].split(" ")[0]
        if os.path.exists(name):
            os.makedirs(kept, exist_ok=True)
            shutil.copy(name, kept)
    elapsed = time.monotonic() - t0
    print(f"mutate_check: {counts['files']} mutated files from {len(sources)} sources, "
          f"{counts['accepted']} accepted, {counts['rejected']} clean rejections, "
          f"{counts['other']} other exits, {counts['crash']} crashes, {counts['hang']} hangs; "
          f"{counts['builds']} of them built into stores; {counts['cli']} also through pcvr info "
          f"--json; {elapsed:.0f} s")
    for f in failures[:50]:
        print("  " + f)
    if failures:
        print(f"  failing files kept in {kept}")
    shutil.rmtree(args.work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
