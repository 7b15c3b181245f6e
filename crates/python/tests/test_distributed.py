"""roughtraj.distributed on a LocalCluster (2 worker processes, loopback only)."""

import os
import signal
import time

import numpy as np
import pytest

distributed = pytest.importorskip("dask.distributed")

import roughtraj as rt  # noqa: E402
import roughtraj._pickle  # noqa: E402,F401
from roughtraj import distributed as rtd  # noqa: E402

from conftest import CRATER, START  # noqa: E402

GOALS = np.array([[3.0 + 0.3 * k, 5.0 - 0.7 * k, 1.0 - 0.2 * k, 1.0] for k in range(12)])


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None, silence_logs=40,
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def same(a, b):
    return np.asarray(a).tobytes() == np.asarray(b).tobytes()


def assert_identical(result, local):
    assert result.status == local.status and result.errors == local.errors
    for key in ("converged", "iterations", "position_error_m", "arc_length_m"):
        assert same(getattr(result, key), getattr(local, key)), key
    assert result.parameters.keys() == local.parameters.keys()
    for k in local.parameters:
        assert same(result.parameters[k], local.parameters[k]), k
    for k in local.terminal_error:
        assert same(result.terminal_error[k], local.terminal_error[k]), k
    assert same(result.violations, local.violations)
    assert result.hazards.keys() == local.hazards.keys()
    for k in local.hazards:
        assert same(result.hazards[k], local.hazards[k]), k


def test_plan_many_is_bit_identical_to_the_local_run(client, planner):
    local = planner.plan_many(START, GOALS)
    result = rtd.plan_many(client, planner, START, GOALS, chunk_size=5, keep_samples=True)
    assert result.tasks == 3 and len(result) == 12
    assert_identical(result, local)
    for k, plan in enumerate(local.plans):
        for col, values in plan.samples.items():
            assert same(result.samples[k][col], values), col
    assert "12 items in 3 tasks" in repr(result)


def test_each_worker_builds_its_planner_once(client, planner):
    before = client.run(rt._pickle.builds)
    rtd.plan_many(client, planner, START, GOALS[:8], chunk_size=1)  # 8 tasks
    after = client.run(rt._pickle.builds)
    assert sum(after.values()) - sum(before.values()) <= len(after)  # once per worker at most


def test_a_failed_item_records_its_error_and_the_rest_go_on(client):
    dem = rt.Terrain.from_array(np.zeros((21, 21)), 0.5, (-2.0, -5.0))
    planner = rt.Planner(dem)
    starts = np.array([[0.0, 0.0, 0.0, 1.0], [50.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]])
    goals = np.array([[3.0, 1.0, 0.5, 1.0], [3.0, 1.0, 0.5, 1.0], [2.0, -1.0, -0.3, 1.0]])
    result = rtd.plan_many(client, planner, starts, goals, chunk_size=1)
    assert result.status == ["converged", "error", "converged"]
    assert_identical(result, planner.plan_many(starts, goals))
    with pytest.raises(rt.RoughtrajInputError, match="row 1"):
        rtd.plan_many(client, planner, [[0, 0, 0, 1.0], [0, np.nan, 0, 1.0]], goals[:2])


def test_settle_is_bit_identical_to_the_local_run(client, crater, rocky7):
    rng = np.random.default_rng(3)
    poses = np.column_stack([rng.uniform(-4, 6, 200), rng.uniform(-4, 5, 200), rng.uniform(-3, 3, 200)])
    local = rt.settle(crater, rocky7, poses)
    result = rtd.settle(client, crater, rocky7, poses, chunk_size=37)
    assert result.tasks == 6 and result.errors == local.errors and same(result.ok, local.ok)
    for k, v in local.columns.items():
        assert same(result.columns[k], v), k


def test_monte_carlo_over_terrains_equals_planning_each(client, rocky7):
    terrains = [
        {"kind": "sum", "terms": [
            {"kind": "wave", "amplitude": 0.05 + 0.02 * k, "kx": 0.9, "ky": 0.6, "phase_x": 0.3 * k},
            {"kind": "bump", "amplitude": 0.2, "cx": 2.0, "cy": 1.0 + 0.1 * k, "sigma": 1.0},
        ]}
        for k in range(6)
    ] + [{"kind": "bump", "amplitude": 1.0, "cx": 0, "cy": 0, "sigma": -1.0}]  # invalid: an item error
    goal = {"x": 4.0, "y": 2.0, "yaw": 0.6, "v": 1.0}
    result = rtd.plan_on_terrains(client, terrains, rocky7, START, goal, chunk_size=2)
    assert result.tasks == 4 and result.status[-1] == "error" and "sigma" in result.errors[-1]
    for k, spec in enumerate(terrains[:-1]):
        plan = rt.Planner(rt.Terrain.from_spec(spec), rocky7).plan(START, goal)
        assert result.status[k] == "converged"
        assert result.parameters["t_f"][k] == plan.parameters["t_f"]
        assert result.parameters["a"][k] == plan.parameters["a"]


def test_a_killed_worker_loses_nothing(client, planner):
    goals = np.concatenate([GOALS] * 3)  # 36 problems in 18 tasks
    local = planner.plan_many(START, goals)
    pids = client.run(os.getpid)
    starts, goals_n = planner._problems(START, goals)
    remote = client.scatter(planner, broadcast=True, hash=False)
    futures = [
        client.submit(rtd._plan_chunk, remote, starts[a:a + 2], goals_n[a:a + 2], False, pure=False)
        for a in range(0, 36, 2)
    ]
    # Kill a worker process (SIGKILL: no clean-up) once the first results are in.
    next(distributed.as_completed(futures))
    victim = max(client.processing().items(), key=lambda kv: len(kv[1]))[0]
    os.kill(pids[victim], signal.SIGKILL)
    parts = client.gather(futures)
    result = rtd._concat_plan_parts(parts, False)
    assert len(result) == 36
    assert_identical(result, local)
    client.wait_for_workers(2, timeout=60)


def test_an_unreachable_scheduler_is_a_clear_error():
    t0 = time.perf_counter()
    with pytest.raises(rtd.SchedulerUnreachableError, match=r"tcp://127\.0\.0\.1:9.*dask scheduler") as e:
        rtd.connect("tcp://127.0.0.1:9", timeout=1.5)
    assert isinstance(e.value, ConnectionError)
    assert time.perf_counter() - t0 < 30


def test_a_sharded_lattice_equals_the_unsharded_run(client):
    spec = {
        "grid": {"resolution_m": 0.25},
        "headings": {"kind": "uniform", "count": 8},
        "ends": {"kind": "band", "min_radius_m": 0.9, "max_radius_m": 1.3, "max_heading_change_rad": 0.8},
        "motion": {"start_speed_m_s": 0.5},
    }
    problem = rt.LatticeProblem.from_spec(spec)
    result = rtd.lattice(client, problem, shards=3)
    assert result.kind == "flat"
    assert result.to_json() == problem.run().to_json()
