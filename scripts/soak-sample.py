#!/usr/bin/env python3
"""The sampler and the checks of scripts/soak.sh.

  soak-sample.py PID DIR      samples the running mirror every 20 ms until PID ends; one
                              TSV row each: seconds, frames processed (rows of its track
                              CSV so far), whether every row since the last sample had
                              the same state, that state, allocations so far, bytes of log
                              so far, and every second RSS (KiB) and open descriptors
  soak-sample.py --check DIR FRAMES EVERY EXIT
                              checks the samples and the log's done line; exit 1 on failure
"""
import os
import re
import struct
import sys
import time

TICK_S = 0.02
# Allocations of an event (a fault, a restart, a state change) may come a little before
# or after its log line: samples this close to a log line are not steady.
MARGIN_S = 0.2


def sample(pid, d):
    counter = os.path.join(d, "allocs")
    log = os.path.join(d, "log.txt")
    csv = os.path.join(d, "track.csv")
    print("t_s\tframes\tsame\tstate\tallocs\tlog_bytes\trss_kib\tfds")
    t0 = time.monotonic()
    offset, frames, state, partial, lastRss = 0, -1, "", b"", -1.0
    while True:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return 0
        try:
            with open(counter, "rb") as f:
                allocs = struct.unpack("=Q", f.read(8))[0]
            with open(csv, "rb") as f:
                f.seek(offset)
                chunk = f.read()
            logBytes = os.path.getsize(log)
        except (FileNotFoundError, struct.error):
            time.sleep(TICK_S)
            continue
        offset += len(chunk)
        data = partial + chunk
        rows = data.split(b"\n")
        partial = rows.pop()
        same = True
        for row in rows:
            frames += 1  # the first row is the header
            if frames == 0:
                continue
            s = row.split(b",", 3)[2].decode()
            same = same and (s == state or state == "")
            state = s
        now = time.monotonic() - t0
        rss = fds = -1
        if now - lastRss >= 1.0:
            try:
                with open(f"/proc/{pid}/status") as f:
                    rss = int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))
                fds = len(os.listdir(f"/proc/{pid}/fd"))
                lastRss = now
            except (FileNotFoundError, ProcessLookupError, AttributeError):
                rss = fds = -1
        print(f"{now:.3f}\t{max(frames, 0)}\t{int(same)}\t{state or '-'}\t{allocs}\t{logBytes}"
              f"\t{rss}\t{fds}", flush=True)
        time.sleep(TICK_S)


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
            t, fr, same, state, allocs, logb, rss, fds = line.rstrip("\n").split("\t")
            rows.append((float(t), int(fr), same == "1", state, int(allocs), int(logb), int(rss),
                         int(fds)))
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

    # Warm-up: the first tenth of the run.
    warm = [r for r in rows if r[1] >= frames // 10]
    # Memory while it runs: the samples taken after the last frame see the process stop.
    mem = [r for r in warm if r[6] >= 0 and r[1] < frames][1:]
    ending = [r for r in rows if r[6] >= 0 and r[1] >= frames]
    verdict(len(mem) >= 3, f"{len(rows)} samples, {len(mem)} of memory after warm-up")
    if len(mem) < 3:
        return 1
    base = mem[0]
    top = max(r[6] for r in mem)
    verdict(top - base[6] < 1024,
            f"RSS {base[6]} KiB after warm-up, at most {top} KiB, {mem[-1][6]} KiB at the end: "
            f"growth {top - base[6]} KiB (limit 1024)")
    if ending:
        print(f"soak: while stopping (after the last frame): RSS {ending[-1][6]} KiB, "
              f"{ending[-1][7]} descriptors")
    fdTop = max(r[7] for r in mem)
    verdict(fdTop <= base[7], f"descriptors {base[7]} after warm-up, at most {fdTop}, "
            f"{mem[-1][7]} at the end")

    # Allocations while steady: between two samples 20 ms apart with frames processed, every
    # row in the same state (TRACK or SEARCH), and no log line within MARGIN_S.
    logTimes = [b[0] for a, b in zip(rows, rows[1:]) if b[5] != a[5]]
    near = set()
    j = 0
    for i, r in enumerate(rows):
        while j < len(logTimes) and logTimes[j] < r[0] - MARGIN_S:
            j += 1
        if j < len(logTimes) and logTimes[j] <= r[0] + MARGIN_S:
            near.add(i)
    per = {}
    start = rows.index(warm[0]) if warm else len(rows)
    for i in range(max(1, start), len(rows)):
        a, b = rows[i - 1], rows[i]
        if i in near or i - 1 in near or not b[2] or b[1] <= a[1] or a[3] != b[3]:
            continue
        if b[3] not in ("TRACK", "SEARCH"):
            continue
        n, f, allocs = per.get(b[3], (0, 0, 0))
        per[b[3]] = (n + 1, f + b[1] - a[1], allocs + b[4] - a[4])
    for state in ("TRACK", "SEARCH"):
        n, f, allocs = per.get(state, (0, 0, 0))
        verdict(n >= 10 and allocs == 0,
                f"steady {state}: {allocs} allocations over {f} frames ({n} samples)")
    total = warm[-1][4] - warm[0][4]
    count = warm[-1][1] - warm[0][1]
    print(f"soak: all allocations after warm-up: {total} over {count} frames "
          f"({total / max(1, count):.5f} per frame; faults, restarts and log lines included)")
    return 0 if ok else 1


if __name__ == "__main__":
    if sys.argv[1] == "--check":
        sys.exit(check(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])))
    sys.exit(sample(int(sys.argv[1]), sys.argv[2]))
