#!/usr/bin/env python3
"""Is this machine able to keep a 120 Hz schedule? A probe for docs/benchmarks.md (issue 5's
jitter bound), independent of fls.

It starts one process per CPU (pinned with os.sched_setaffinity), each keeping a 120 Hz schedule
of k * period on the monotonic clock: sleep until 2 ms before the tick, then busy-spin. A tick
served more than --late-ms late means the process was not running. When such pauses happen on
every CPU at the same moments, the whole (virtual) machine was stopped, and nothing a program
inside it does can keep a 2 ms bound.

usage: scripts/bench-scheduler-pauses.py [--seconds 20] [--late-ms 2]
"""
import argparse
import multiprocessing as mp
import os
import time

PERIOD = 1.0 / 120.0


def probe(cpu, seconds, late_s, start, out):
    os.sched_setaffinity(0, {cpu})
    late = []
    n = int(seconds / PERIOD)
    for k in range(n):
        due = start + k * PERIOD
        while True:
            now = time.monotonic()
            if now >= due:
                break
            if due - now > 0.002:
                time.sleep(due - now - 0.002)
        if now - due > late_s:
            late.append((due, now - due))
    out.put((cpu, n, late))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--late-ms", type=float, default=2.0)
    a = ap.parse_args()
    cpus = sorted(os.sched_getaffinity(0))
    start = time.monotonic() + 0.5
    q = mp.Queue()
    procs = [mp.Process(target=probe, args=(c, a.seconds, a.late_ms / 1000.0, start, q)) for c in cpus]
    for p in procs:
        p.start()
    results = sorted(q.get() for _ in procs)
    for p in procs:
        p.join()
    for cpu, n, late in results:
        worst = sorted(l for _, l in late)
        k = max(1, n // 100)  # the 1 % latest ticks
        p99 = f"{worst[-k] * 1000:.1f} ms" if len(worst) >= k else f"< {a.late_ms:g} ms"
        mx = f"{worst[-1] * 1000:.1f} ms" if worst else f"< {a.late_ms:g} ms"
        print(f"cpu {cpu}: {n} ticks, {len(late)} late > {a.late_ms:g} ms ({100.0 * len(late) / n:.1f} %), "
              f"lateness p99 {p99}, max {mx}")
    if len(results) >= 2:
        (c0, _, a0), (c1, _, a1) = results[0], results[1]
        both = sum(1 for d, _ in a0 if any(abs(d - e) < 0.02 for e, _ in a1))
        print(f"late ticks of cpu {c0} with a late tick of cpu {c1} within 20 ms: {both} of {len(a0)}")


if __name__ == "__main__":
    main()
