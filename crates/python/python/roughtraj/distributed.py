"""Batches of plans and settles, and lattice runs, sharded across a Dask cluster (``pip install roughtraj[distributed]``).

Works with any ``dask.distributed.Client``: a ``LocalCluster``, a ``dask scheduler`` +
``dask worker`` cluster, or an HPC cluster through dask-jobqueue. See docs/distributed.md.

- The planner (terrain + vehicle + options) is scattered once to every worker (``broadcast``):
  each worker unpickles, i.e. builds, its terrain and planner once, not per task.
- Problems are split into chunks (one task each); every chunk is solved by
  ``Planner.plan_many(..., threads=1)`` on the worker (Dask runs one task per worker thread).
- Results are gathered in input order. A failed item records its error (``status[i] ==
  "error"``) and the rest go on. Every item is solved independently of the others, so the
  results are bit for bit those of a local ``Planner.plan_many`` call, whatever the chunking,
  the number of workers, or the retries after a worker dies (Dask reruns the lost tasks; each
  task's result is kept once, by its position).
- ``lattice(client, problem, shards)`` runs the shards of a lattice (``LatticeProblem.run(shard=
  (i, n))``, one task each) and merges them on the client: the result equals an unsharded run
  bit for bit.

Example::

    from dask.distributed import Client
    import roughtraj as rt
    from roughtraj import distributed

    client = distributed.connect("tcp://scheduler:8786")
    planner = rt.Planner(rt.Terrain.from_file("site.tif"), rt.Vehicle.preset("rocky7"))
    result = distributed.plan_many(client, planner, starts, goals)
    print(result.converged.mean(), result.parameters["t_f"])
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from . import _roughtraj as _rt

__all__ = [
    "BatchResult",
    "SchedulerUnreachableError",
    "SettleResult",
    "connect",
    "lattice",
    "plan_many",
    "plan_on_terrains",
    "settle",
]


class SchedulerUnreachableError(ConnectionError):
    """The Dask scheduler could not be reached at the given address within the timeout."""


def _client_module():
    try:
        from dask import distributed as dd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "roughtraj.distributed needs dask.distributed: pip install 'roughtraj[distributed]'"
        ) from e
    return dd


def connect(address: str, timeout: float = 10.0):
    """A ``dask.distributed.Client`` connected to the scheduler at ``address``
    (``tcp://host:8786``). Raises ``SchedulerUnreachableError`` (a ``ConnectionError``) with the
    address and what to do when nothing answers within ``timeout`` seconds."""
    dd = _client_module()
    try:
        return dd.Client(address, timeout=timeout)
    except (OSError, TimeoutError) as e:
        raise SchedulerUnreachableError(
            f"cannot reach a Dask scheduler at {address!r} within {timeout:g} s ({e}). "
            "Start one (`dask scheduler`, then `dask worker ADDRESS` on each machine) and pass "
            "its address, e.g. tcp://HOST:8786, or pass a dask.distributed.Client."
        ) from e


def _as_client(client, timeout: float = 10.0):
    if isinstance(client, str):
        return connect(client, timeout=timeout)
    return client


def _chunks(n: int, chunk_size: int | None, client) -> list[tuple[int, int]]:
    if chunk_size is None:
        threads = max(1, sum(client.nthreads().values()))
        chunk_size = max(1, math.ceil(n / (4 * threads)))
    if chunk_size < 1:
        raise _rt.RoughtrajInputError(f"chunk_size must be at least 1; got {chunk_size}")
    return [(a, min(n, a + chunk_size)) for a in range(0, n, chunk_size)]


@dataclass
class BatchResult:
    """Results of a distributed plan batch, in input order (the fields of
    ``PlanBatch.to_dict()``; ``samples[i]`` holds item i's trajectory columns when asked for)."""

    status: list[str]
    errors: list[str | None]
    converged: np.ndarray
    iterations: np.ndarray
    position_error_m: np.ndarray
    arc_length_m: np.ndarray
    solve_time_ms: np.ndarray
    parameters: dict[str, np.ndarray]
    terminal_error: dict[str, np.ndarray]
    hazards: dict[str, np.ndarray]
    violations: np.ndarray
    samples: list[dict[str, np.ndarray] | None] | None = None
    tasks: int = 0

    def __len__(self) -> int:
        return len(self.status)

    def __repr__(self) -> str:
        c = sum(s == "converged" for s in self.status)
        r = sum(s == "rejected" for s in self.status)
        e = sum(s == "error" for s in self.status)
        return (
            f"BatchResult({len(self)} items in {self.tasks} tasks: {c} converged, "
            f"{len(self) - c - r - e} not converged, {r} rejected, {e} errors)"
        )


_ARRAYS = (
    "converged",
    "iterations",
    "position_error_m",
    "arc_length_m",
    "solve_time_ms",
    "violations",
)


def _concat_plan_parts(parts: Sequence[dict[str, Any]], keep_samples: bool) -> BatchResult:
    parts = list(parts)
    params = sorted({k for p in parts for k in p["parameters"]})
    out: dict[str, Any] = {
        "status": [s for p in parts for s in p["status"]],
        "errors": [e for p in parts for e in p["errors"]],
    }
    for key in _ARRAYS:
        out[key] = np.concatenate([np.asarray(p[key]) for p in parts]) if parts else np.array([])
    nan = lambda p: np.full(len(p["status"]), np.nan)  # noqa: E731
    out["parameters"] = {
        k: np.concatenate([p["parameters"].get(k, nan(p)) for p in parts]) for k in params
    }
    comps = sorted({k for p in parts for k in p["terminal_error"]})
    out["terminal_error"] = {
        k: np.concatenate([p["terminal_error"].get(k, nan(p)) for p in parts]) for k in comps
    }
    measures = sorted({k for p in parts for k in p["hazards"]})
    out["hazards"] = {k: np.concatenate([p["hazards"].get(k, nan(p)) for p in parts]) for k in measures}
    if keep_samples:
        out["samples"] = [s for p in parts for s in p["samples"]]
    return BatchResult(**out, tasks=len(parts))


def _plan_chunk(planner, starts: np.ndarray, goals: np.ndarray, keep_samples: bool):
    """A task: one chunk of problems on this worker's planner (scattered once per worker)."""
    batch = planner.plan_many(starts, goals, threads=1)
    part = batch.to_dict()
    if keep_samples:
        part["samples"] = [p.samples if p is not None else None for p in batch.plans]
    return part


def plan_many(
    client,
    planner: _rt.Planner,
    starts,
    goals,
    *,
    chunk_size: int | None = None,
    keep_samples: bool = False,
    retries: int = 0,
) -> BatchResult:
    """``planner.plan_many(starts, goals)`` sharded across a Dask cluster.

    ``client``: a ``dask.distributed.Client`` or a scheduler address. ``starts``/``goals`` as
    for ``Planner.plan_many`` (bad input raises ``RoughtrajInputError`` here, before any task
    runs). ``chunk_size``: problems per task (default: about 4 tasks per worker thread).
    ``keep_samples``: also return every trajectory's columns. ``retries``: Dask retries of a
    task that raised (a worker that dies is handled by Dask's scheduler regardless)."""
    client = _as_client(client)
    starts, goals = planner._problems(starts, goals)
    n = len(starts)
    remote = client.scatter(planner, broadcast=True, hash=False)
    futures = [
        client.submit(
            _plan_chunk, remote, starts[a:b], goals[a:b], keep_samples, pure=False, retries=retries
        )
        for a, b in _chunks(n, chunk_size, client)
    ]
    return _concat_plan_parts(client.gather(futures), keep_samples)


def _plan_terrains_chunk(items, vehicle, options: dict, keep_samples: bool):
    """A task: problems each on its own terrain (spec dicts or Terrains)."""
    parts = []
    for terrain, start, goal in items:
        if isinstance(terrain, dict):
            try:
                terrain = _rt.Terrain.from_spec(terrain)
            except _rt.RoughtrajInputError as e:
                parts.append(_error_part(str(e), keep_samples))
                continue
        planner = _rt.Planner(terrain, vehicle, **options)
        parts.append(_plan_chunk(planner, start[None, :], goal[None, :], keep_samples))
    return parts


def _error_part(message: str, keep_samples: bool) -> dict[str, Any]:
    part = {
        "status": ["error"],
        "errors": [message],
        "converged": np.array([False]),
        "iterations": np.array([-1]),
        "violations": np.array([-1]),
        "parameters": {},
        "terminal_error": {},
        "hazards": {},
    }
    for key in ("position_error_m", "arc_length_m", "solve_time_ms"):
        part[key] = np.array([np.nan])
    if keep_samples:
        part["samples"] = [None]
    return part


def plan_on_terrains(
    client,
    terrains: Sequence[dict | _rt.Terrain],
    vehicle: _rt.Vehicle | None,
    starts,
    goals,
    *,
    options: dict | None = None,
    chunk_size: int | None = None,
    keep_samples: bool = False,
) -> BatchResult:
    """Monte Carlo over terrains: problem i is ``starts[i] -> goals[i]`` on ``terrains[i]`` (a
    spec dict, built on the worker, or a ``Terrain``). A single start or goal is shared. A
    terrain spec that cannot be built is that item's error. Results in input order."""
    client = _as_client(client)
    vehicle = vehicle if vehicle is not None else _rt.Vehicle.preset("rocky7")
    options = dict(options or {})
    _rt.Planner(_rt.Terrain.from_spec({"kind": "plane"}), vehicle, **options)  # checks options
    n = len(terrains)
    starts, goals = _rt.Planner._problems(starts, goals, n)
    items = list(zip(terrains, starts, goals))
    remote_vehicle = client.scatter(vehicle, broadcast=True, hash=False)
    futures = [
        client.submit(
            _plan_terrains_chunk, items[a:b], remote_vehicle, options, keep_samples, pure=False
        )
        for a, b in _chunks(n, chunk_size, client)
    ]
    parts = [p for chunk in client.gather(futures) for p in chunk]
    result = _concat_plan_parts(parts, keep_samples)
    result.tasks = len(futures)
    return result


@dataclass
class SettleResult:
    """Results of a distributed settle batch, in input order (see ``SettleBatch``)."""

    columns: dict[str, np.ndarray]
    ok: np.ndarray
    errors: list[str | None]
    tasks: int = 0

    def __len__(self) -> int:
        return len(self.errors)

    def __repr__(self) -> str:
        return f"SettleResult({len(self)} poses in {self.tasks} tasks: {int(self.ok.sum())} settled)"


def _settle_chunk(model, poses: np.ndarray):
    terrain, vehicle = model
    return _rt.settle(terrain, vehicle, poses, threads=1).to_dict()


def settle(
    client,
    terrain: _rt.Terrain,
    vehicle: _rt.Vehicle | None,
    poses,
    *,
    chunk_size: int | None = None,
) -> SettleResult:
    """``roughtraj.settle(terrain, vehicle, poses)`` sharded across a Dask cluster; the terrain
    and vehicle are scattered once to every worker. Results in input order."""
    client = _as_client(client)
    vehicle = vehicle if vehicle is not None else _rt.Vehicle.preset("rocky7")
    poses = np.ascontiguousarray(poses, dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise _rt.RoughtrajInputError(
            f"`poses` must be an (N, 3) array of x, y, yaw (m, m, rad); got shape {poses.shape}"
        )
    if not np.isfinite(poses).all():
        row = int(np.argwhere(~np.isfinite(poses))[0][0])
        raise _rt.RoughtrajInputError(f"`poses` has a non-finite value at row {row}")
    remote = client.scatter((terrain, vehicle), broadcast=True, hash=False)
    bounds = _chunks(len(poses), chunk_size, client)
    futures = [client.submit(_settle_chunk, remote, poses[a:b], pure=False) for a, b in bounds]
    parts = client.gather(futures)
    keys: Iterable[str] = parts[0]["columns"].keys() if parts else []
    columns = {k: np.concatenate([p["columns"][k] for p in parts]) for k in keys}
    ok = np.concatenate([p["ok"] for p in parts]) if parts else np.array([], dtype=bool)
    errors = [e for p in parts for e in p["errors"]]
    return SettleResult(columns=columns, ok=ok, errors=errors, tasks=len(futures))



def _lattice_shard(problem, index: int, count: int) -> str:
    """A task: one shard of a lattice run on this worker (one thread), as shard-file JSON."""
    return problem.run(shard=(index, count), threads=1).to_json()


def lattice(client, problem: _rt.LatticeProblem, shards: int | None = None, *, retries: int = 0):
    """``problem.run()`` sharded across a Dask cluster: ``shards`` tasks (default: four per
    worker thread), each solving part i of n of the jobs (``LatticeProblem.run(shard=(i, n))``,
    the CLI's ``--shard i/n``); the shard files are merged on the client into a
    ``LatticeResult`` equal bit for bit to an unsharded run. The problem is scattered once to
    every worker (it pickles as its spec). A bad spec raises ``LatticeError`` when the problem
    is made, before any task runs; a heading without a feasible primitive raises it at the
    merge."""
    client = _as_client(client)
    if shards is None:
        shards = 4 * max(1, sum(client.nthreads().values()))
    if shards < 1:
        raise _rt.RoughtrajInputError(f"shards must be at least 1; got {shards}")
    remote = client.scatter(problem, broadcast=True, hash=False)
    futures = [
        client.submit(_lattice_shard, remote, i, shards, pure=False, retries=retries)
        for i in range(shards)
    ]
    return problem.merge(client.gather(futures))
