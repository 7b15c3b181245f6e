"""Measures that Planner.plan releases the GIL: two Python threads planning at once vs one.

    python crates/python/examples/gil_release.py [--plans 20] [--repeats 5]

Runs the crater demo plan `--plans` times in one thread, then the same number in each of two
threads started together (twice the work), and prints the wall-clock times, their ratio
(two threads / one thread: 1.0 = perfect overlap on 2 free cores, 2.0 = serialised, as a held
GIL would give), and the machine's load average before and after (other processes compete for
the cores: the ratio is only meaningful when the load is below the core count). The best of
`--repeats` runs of each is taken, to be robust to other processes' bursts.

This is a measurement script, not a test (a timing assertion is flaky on a shared machine);
the pytest suite checks GIL release robustly (a counting thread advances while plans run).
"""

from __future__ import annotations

import argparse
import os
import threading
import time

import roughtraj as rt

START = {"x": 0.0, "y": 0.0, "yaw": 0.0, "v": 1.0, "omega": 0.0}
GOAL = {"x": 3.0, "y": 5.0, "yaw": 1.0, "v": 1.0, "omega": 0.0}
CRATER = {"kind": "crater", "cx": 1.0, "cy": 0.5, "radius": 4.5, "depth": 1.5,
          "rim_height": 0.4, "rim_width": 1.0}


def timed_threads(planner: rt.Planner, threads: int, plans: int) -> float:
    barrier = threading.Barrier(threads + 1)

    def work():
        barrier.wait()
        for _ in range(plans):
            planner.plan(START, GOAL)

    pool = [threading.Thread(target=work) for _ in range(threads)]
    for t in pool:
        t.start()
    barrier.wait()
    t0 = time.perf_counter()
    for t in pool:
        t.join()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plans", type=int, default=20, help="plans per thread")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    planner = rt.Planner(rt.Terrain.from_spec(CRATER), rt.Vehicle.preset("rocky7"))
    planner.plan(START, GOAL)  # warm-up
    load0 = os.getloadavg()
    one = min(timed_threads(planner, 1, args.plans) for _ in range(args.repeats))
    two = min(timed_threads(planner, 2, args.plans) for _ in range(args.repeats))
    load1 = os.getloadavg()
    print(f"cores           {os.cpu_count()}")
    print(f"load average    {load0[0]:.2f} before, {load1[0]:.2f} after (1 min)")
    print(f"one thread      {one:.3f} s for {args.plans} plans ({1e3 * one / args.plans:.1f} ms per plan)")
    print(f"two threads     {two:.3f} s for 2 x {args.plans} plans")
    print(f"ratio           {two / one:.2f} (1.0 = full overlap, 2.0 = serialised)")


if __name__ == "__main__":
    main()
