"""A Monte Carlo study of random terrains on a Dask cluster, and what it costs.

    python crates/python/examples/monte_carlo.py [--terrains 1000] [--scheduler tcp://host:8786]

Without --scheduler it starts a LocalCluster of 2 worker processes (1 thread each) on
loopback. It plans the same start -> goal over N random rolling terrains (a sum of three waves
and a bump whose amplitudes, wave numbers and phases are drawn from a seeded generator), first
in this process on one thread, then on the cluster, checks that both give the same parameters
bit for bit, and prints the speed-up and the per-task overhead (the round trip of an empty
task, and the cluster run's time beyond its share of the one-thread compute time, per task).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import roughtraj as rt
from roughtraj import distributed as rtd


def random_terrains(n: int, seed: int = 1) -> list[dict]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        waves = [
            {
                "kind": "wave",
                "amplitude": float(rng.uniform(0.02, 0.12)),
                "kx": float(rng.uniform(0.3, 1.5)),
                "ky": float(rng.uniform(0.3, 1.5)),
                "phase_x": float(rng.uniform(0, 6.3)),
                "phase_y": float(rng.uniform(0, 6.3)),
            }
            for _ in range(3)
        ]
        bump = {"kind": "bump", "amplitude": float(rng.uniform(-0.3, 0.3)), "cx": 2.5,
                "cy": float(rng.uniform(-1, 2)), "sigma": 1.2}
        out.append({"kind": "sum", "terms": waves + [bump]})
    return out


def noop(x):
    return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--terrains", type=int, default=1000)
    ap.add_argument("--scheduler", default=None, help="address of a running dask scheduler")
    ap.add_argument("--chunk-size", type=int, default=None)
    args = ap.parse_args()

    from dask.distributed import Client, LocalCluster

    start = {"x": 0.0, "y": 0.0, "yaw": 0.0, "v": 1.0}
    goal = {"x": 5.0, "y": 2.0, "yaw": 0.7, "v": 1.0}
    vehicle = rt.Vehicle.preset("rocky7")
    terrains = random_terrains(args.terrains)

    t0 = time.perf_counter()
    local = []
    for spec in terrains:
        try:
            local.append(rt.Planner(rt.Terrain.from_spec(spec), vehicle).plan(start, goal).parameters["t_f"])
        except rt.NotConvergedError as e:
            local.append(e.plan.parameters["t_f"])
        except rt.RoughtrajPlanError:
            local.append(float("nan"))
    serial = time.perf_counter() - t0

    if args.scheduler:
        client, cluster = rtd.connect(args.scheduler), None
    else:
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    workers = len(client.nthreads())
    rtd.plan_on_terrains(client, terrains[:4], vehicle, start, goal, chunk_size=1)  # warm up imports

    t0 = time.perf_counter()
    result = rtd.plan_on_terrains(client, terrains, vehicle, start, goal, chunk_size=args.chunk_size)
    cluster_time = time.perf_counter() - t0
    same = np.array(local).tobytes() == result.parameters["t_f"].tobytes()

    n_noop = 200
    t0 = time.perf_counter()
    client.gather([client.submit(noop, k, pure=False) for k in range(n_noop)])
    noop_ms = (time.perf_counter() - t0) / n_noop * 1e3

    converged = int(np.sum(result.converged))
    print(f"terrains            {len(terrains)} ({converged} converged)")
    print(f"one thread, local   {serial:.2f} s ({serial / len(terrains) * 1e3:.1f} ms per plan)")
    print(f"cluster             {cluster_time:.2f} s on {workers} workers, {result.tasks} tasks")
    print(f"speed-up            {serial / cluster_time:.2f}x")
    print(f"empty task          {noop_ms:.2f} ms per task (submit + run + gather, {n_noop} tasks)")
    print(f"overhead per task   {(cluster_time - serial / workers) / result.tasks * 1e3:.1f} ms "
          "(cluster time beyond the ideal split of the serial time)")
    print(f"bit-identical       {same}")
    client.close()
    if cluster is not None:
        cluster.close()


if __name__ == "__main__":
    main()
