#!/usr/bin/env python3
"""The sampler and the checks of scripts/soak.sh.

  soak-sample.py PID DIR      samples the running mirror at each write of DIR/status.json
                              (at most once a second) until PID ends; one TSV row each:
                              processed frames, state, allocations so far, RSS (KiB),
                              open descriptors, bytes of log so far
  soak-sample.py --check DIR FRAMES EVERY EXIT
                              checks the samples and the log's done line; exit 1 on failure
"""
import json
import os
import re
import struct
import sys
import time


def sample(pid, d):
    status = os.path.join(d, "status.json")
    counter = os.path.join(d, "allocs")
    log = os.path.join(d, "log.txt")
    print("processed\tstate\tallocs\trss_kib\tfds\tlog_bytes")
    last = None
    while True:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return 0
        try:
            mtime = os.stat(status).st_mtime_ns
        except FileNotFoundError:
            mtime = None
        if mtime is not None and mtime != last:
            last = mtime
            try:
                with open(counter, "rb") as f:
                    allocs = struct.unpack("=Q", f.read(8))[0]
                with open(status) as f:
                    s = json.load(f)
                with open(f"/proc/{pid}/status") as f:
                    rss = int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))
                fds = len(os.listdir(f"/proc/{pid}/fd"))
                logBytes = os.path.getsize(log)
            except (FileNotFoundError, ProcessLookupError, ValueError, struct.error,
                    AttributeError):
                time.sleep(0.02)
                continue  # the process is ending, or the file is being replaced
            print(f"{s['frames']['processed']}\t{s['state']}\t{allocs}\t{rss}\t{fds}\t{logBytes}",
                  flush=True)
        time.sleep(0.02)


def done_counts(log):
    line = [l for l in log.splitlines() if "done: " in l]
    if not line:
        return None
    return {k.strip(): int(v) for v, k in
            ((m.group(2), m.group(1)) for m in re.finditer(r"([a-z ]+) (\d+)", line[-1].split("done: ")[1]))}


def check(d, frames, every, exit_status):
    ok = True

    def verdict(good, text):
        nonlocal ok
        ok = ok and good
        print(f"soak: {'ok  ' if good else 'FAIL'} {text}")

    with open(os.path.join(d, "log.txt")) as f:
        log = f.read()
    rows = []
    with open(os.path.join(d, "samples.tsv")) as f:
        next(f)
        for line in f:
            p, state, allocs, rss, fds, logb = line.split("\t")
            rows.append((int(p), state, int(allocs), int(rss), int(fds), int(logb)))
    verdict(exit_status == 0, f"exit status {exit_status}")
    done = done_counts(log)
    verdict(done is not None, "the log ends with its done line")
    if done is None:
        return 1
    verdict(done["processed"] == frames, f"{done['processed']} of {frames} frames processed")

    # Faults: offsets in each period of `every` delivered frames (captured + damaged).
    delivered = done["captured"] + done["corrupt"]
    def happened(offset, last=0):
        return sum(1 for k in range(delivered // every + 1) if k * every + offset + last < delivered)
    stalls, unplugs = happened(every // 4), happened(every // 2)
    damaged = 3 * happened(every * 3 // 4, 2)
    backs = len(re.findall(r"camera \S+: back", log))
    verdict(done["stalls"] >= stalls and done["stalls"] <= 2 * (stalls + 1),
            f"stalls: {stalls} injected, {done['stalls']} detected and restarted")
    verdict(unplugs <= done["reconnects"] <= unplugs + 1 and backs == done["reconnects"],
            f"unplugs: {unplugs} injected, {done['reconnects']} reconnected ({backs} 'back' lines)")
    verdict(damaged <= done["corrupt"] <= damaged + 3,
            f"damaged frames: {damaged} injected, {done['corrupt']} dropped")
    verdict(done["captured"] == done["processed"] + done["dropped"] + done["unused"],
            "captured = processed + dropped + unused")

    # Warm-up: the first tenth of the run (and at least the first three samples).
    warm = [r for r in rows if r[0] >= frames // 10][1:]
    verdict(len(warm) >= 3, f"{len(rows)} samples, {len(warm)} after warm-up")
    if len(warm) < 3:
        return 1
    base = warm[0]
    growth = max(r[3] for r in warm) - base[3]
    verdict(growth < 1024,
            f"RSS {base[3]} KiB after warm-up, at most {max(r[3] for r in warm)} KiB, "
            f"{warm[-1][3]} KiB at the end: growth {growth} KiB (limit 1024)")
    fdGrowth = max(r[4] for r in warm) - base[4]
    verdict(fdGrowth <= 0, f"descriptors {base[4]} after warm-up, at most "
            f"{max(r[4] for r in warm)}, {warm[-1][4]} at the end")

    # Allocations in steady windows: between two samples with the same state at both, no
    # log line between them, and frames processed.
    per = {}
    for a, b in zip(warm, warm[1:]):
        if a[1] != b[1] or a[5] != b[5] or b[0] <= a[0] or a[1] not in ("TRACK", "SEARCH"):
            continue
        n, f, allocs = per.get(a[1], (0, 0, 0))
        per[a[1]] = (n + 1, f + b[0] - a[0], allocs + b[2] - a[2])
    for state in ("TRACK", "SEARCH"):
        n, f, allocs = per.get(state, (0, 0, 0))
        verdict(n > 0 and allocs == 0,
                f"steady {state}: {allocs} allocations over {f} frames in {n} windows")
    total = warm[-1][2] - base[2]
    print(f"soak: all allocations after warm-up: {total} over {warm[-1][0] - base[0]} frames "
          f"({total / max(1, warm[-1][0] - base[0]):.4f} per frame; faults, restarts and log "
          f"lines included)")
    return 0 if ok else 1


if __name__ == "__main__":
    if sys.argv[1] == "--check":
        sys.exit(check(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])))
    sys.exit(sample(int(sys.argv[1]), sys.argv[2]))
