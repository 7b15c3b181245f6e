"""Planner, Plan, PlanBatch: the crater demo (and the CLI's figures), errors, files, GIL release."""

import csv
import json
import math
import pickle
from pathlib import Path
import subprocess
import threading
import time

import numpy as np
import pytest

import roughtraj as rt

from conftest import CRATER, EXAMPLES, GOAL, START

COLUMNS = "t,x,y,z,roll,pitch,yaw,v_cmd,omega_cmd,v,omega".split(",")


@pytest.fixture(scope="module")
def demo(planner):
    return planner.plan(START, GOAL)


def test_crater_demo_reaches_the_goal_as_in_the_paper(demo):
    assert demo.converged and demo.failure is None
    assert demo.iterations == 3  # the paper: 3 iterations
    # The goal in the world frame (start at the origin facing +x): the trajectory's last sample.
    s = demo.samples
    assert abs(s["x"][-1] - 3.0) < 1e-3 and abs(s["y"][-1] - 5.0) < 1e-3
    assert abs(s["yaw"][-1] - 1.0) < 1e-2
    miss = demo.report["flat_miss"]
    # The paper: the 2D solution misses by 45.3 cm = 6.2% of its arc on the crater.
    assert 0.35 < miss["distance_m"] < 0.5 and 5.5 < miss["percent_of_arc"] < 7.0
    # The arc length is the integral of |v| dt along the samples (trapezoid rule within 1 mm).
    arc = float(np.sum(0.5 * (np.abs(s["v"][1:]) + np.abs(s["v"][:-1])) * np.diff(s["t"])))
    assert demo.report["arc_length_m"] == pytest.approx(arc, abs=1e-3)


def test_samples_have_the_csv_columns_and_the_crater_shape(demo, crater, rocky7):
    s = demo.samples
    wheels = [w.lower() for w in rocky7.wheel_names]
    expected = COLUMNS + rocky7.joint_names + [f"{w}_{c}" for w in wheels for c in "xyz"]
    hazards = ["stability_margin", "clearance", "joint_margin", "lifted_wheels", "hazard_flags"]
    assert list(s) == expected + hazards + [f"{w}_gap" for w in wheels]
    n = len(s["t"])
    assert all(v.shape == (n,) and v.dtype == np.float64 for v in s.values())
    # Every contact point lies on the terrain (the suspension's contact condition, to 1 mm).
    for w in wheels:
        h = crater.sample(s[f"{w}_x"], s[f"{w}_y"])
        assert np.max(np.abs(s[f"{w}_z"] - h)) < 1e-3


def test_parameters_and_terminal_error(demo):
    p = demo.parameters
    assert set(p) == {"a", "b", "c", "t_f", "v0", "omega0"}
    assert p["v0"] == 1.0 and p["omega0"] == 0.0
    assert demo.samples["t"][-1] == pytest.approx(p["t_f"], abs=1e-12)
    e = demo.terminal_error
    assert set(e) == {"x", "y", "yaw", "omega", "v"}
    assert math.hypot(e["x"], e["y"]) == pytest.approx(demo.report["position_error_m"], abs=1e-15)
    assert "Plan(converged=True, iterations=3" in repr(demo)


def test_figures_equal_the_clis(cli, demo):
    out = subprocess.run(
        [cli, "plan", str(EXAMPLES / "crater.toml"), "--json"], capture_output=True, text=True, check=True
    )
    theirs = json.loads(out.stdout)
    ours = demo.report
    for key in ("solve_time_ms", "scenario"):
        theirs.pop(key), ours.pop(key)
    assert ours == theirs  # every figure, bit for bit (floats round-trip through JSON)


def test_scenario_from_file_plans_the_same(demo):
    sc = rt.Scenario.from_file(EXAMPLES / "crater.toml")
    assert sc.start == START and sc.goal == GOAL
    assert sc.terrain.spec == CRATER
    plan = sc.plan()
    assert plan.parameters == demo.parameters
    assert rt.Scenario.crater_demo().plan().parameters == demo.parameters


def test_csv_and_json_files_round_trip(demo, tmp_path):
    path = tmp_path / "traj.csv"
    demo.to_csv(path)
    with open(path) as f:
        header = next(csv.reader(f))
    assert header == list(demo.samples)
    table = np.genfromtxt(path, delimiter=",", skip_header=1)
    for k, name in enumerate(header):
        assert table[:, k].tobytes() == demo.samples[name].tobytes(), name
    demo.to_json(tmp_path / "traj.json")
    doc = json.loads((tmp_path / "traj.json").read_text())
    assert doc["columns"] == header and doc["report"]["converged"] is True
    with pytest.raises(rt.RoughtrajInputError, match=".csv"):
        demo.to_csv(tmp_path / "traj.txt")
    with pytest.raises(OSError):
        demo.to_csv(tmp_path / "no" / "such" / "dir.csv")


def test_start_and_goal_as_sequences_or_arrays_equal_dicts(planner, demo):
    a = planner.plan([0.0, 0.0, 0.0, 1.0], np.array([3.0, 5.0, 1.0, 1.0, 0.0], dtype=np.float32))
    assert a.parameters == demo.parameters


def test_not_converged_carries_the_best_plan(crater):
    tight = rt.Planner(crater, max_iterations=1, tolerances={"x_m": 1e-9, "y_m": 1e-9, "yaw_rad": 1e-9, "omega_rad_s": 1e-9})
    with pytest.raises(rt.NotConvergedError) as e:
        tight.plan(START, GOAL)
    assert isinstance(e.value, rt.RoughtrajPlanError) and isinstance(e.value, RuntimeError)
    best = e.value.plan
    assert isinstance(best, rt.Plan) and not best.converged and best.failure
    assert "did not converge" in str(e.value)
    assert len(best.samples["t"]) > 10


def test_input_errors_are_value_errors_with_the_rust_message(crater):
    with pytest.raises(rt.RoughtrajInputError, match="unknown field `max_iteration`"):
        rt.Planner(crater, max_iteration=3)
    with pytest.raises(rt.RoughtrajInputError, match="non-finite|finite"):
        rt.Planner(crater).plan({**START, "x": float("nan")}, GOAL)
    with pytest.raises(rt.RoughtrajInputError, match="non-finite"):
        rt.Planner(crater).plan(START, [3.0, np.nan, 1.0, 1.0])
    with pytest.raises(rt.RoughtrajInputError, match="missing field `v`"):
        rt.Planner(crater).plan({"x": 0, "y": 0}, GOAL)
    with pytest.raises(rt.RoughtrajInputError, match="4 or 5 columns"):
        rt.Planner(crater).plan([0.0, 0.0], GOAL)
    with pytest.raises(ValueError, match="contact"):
        rt.Vehicle.preset("rocky7", contact="sticky")
    with pytest.raises(rt.RoughtrajInputError, match="preset"):
        rt.Vehicle.preset("rocky8")


def test_off_map_start_is_a_plan_error():
    dem = rt.Terrain.from_array(np.zeros((11, 11)), 1.0)
    with pytest.raises(rt.RoughtrajPlanError, match="outside the terrain"):
        rt.Planner(dem).plan({"x": 20.0, "y": 5.0, "yaw": 0.0, "v": 1.0}, GOAL)
    with pytest.raises(rt.RoughtrajPlanError, match="off the terrain"):
        rt.Planner(dem).plan({"x": 0.0, "y": 5.0, "yaw": 0.0, "v": 1.0}, {"x": 2.0, "y": 0.0, "v": 1.0})


def test_vehicle_from_file_and_options(tmp_path, crater):
    path = tmp_path / "vehicle.toml"
    path.write_text('preset = "rocky7"\ncontact = "vertical"\n[actuation]\ndrive_tau_s = 0.1\nsteer_tau_s = 0.2\n')
    v = rt.Vehicle.from_file(path)
    assert v.spec["contact"] == "vertical" and v.spec["actuation"]["drive_tau_s"] == 0.1
    assert "with actuator dynamics" in repr(v)
    p = rt.Planner(crater, v, max_iterations=30)
    assert p.options["max_iterations"] == 30
    plan = p.plan(START, GOAL)
    assert plan.converged and "d" in plan.parameters  # lagged actuators free the speed slope d
    assert pickle.loads(pickle.dumps(v)).spec == v.spec


def test_vehicle_from_a_vehicle_file_and_the_presets(tmp_path):
    examples = Path(__file__).resolve().parents[3] / "examples"
    v = rt.Vehicle.from_file(examples / "my-rover.toml")
    assert v.name == "my-rover"
    assert v.wheel_names == ["lf", "rf", "lr", "rr"] and v.joint_names == []
    husky = rt.Vehicle.preset("husky")
    assert husky.name == "husky" and len(husky.wheel_names) == 4
    assert rt.Vehicle.preset("osr").wheel_names == ["lf", "lm", "lr", "rf", "rm", "rr"]
    bad = tmp_path / "bad.toml"
    bad.write_text((examples / "my-rover.toml").read_text().replace("mass_kg = 20.0", "mass_kg = -1.0"))
    with pytest.raises(rt.RoughtrajInputError, match="body.mass_kg"):
        rt.Vehicle.from_file(bad)


GOALS = [{"x": 3.0 + 0.4 * k, "y": 5.0 - 0.9 * k, "yaw": 1.0 - 0.3 * k, "v": 1.0} for k in range(5)]


def test_plan_many_equals_one_by_one_bit_for_bit(planner):
    one_by_one = [planner.plan(START, g) for g in GOALS]
    for threads in (1, 2):
        batch = planner.plan_many(START, GOALS, threads=threads)
        assert batch.status == ["converged"] * 5 and batch.converged.all()
        for k, single in enumerate(one_by_one):
            assert batch[k].parameters == single.parameters
            assert batch[k].samples["z"].tobytes() == single.samples["z"].tobytes()
        assert batch.parameters["t_f"].tolist() == [p.parameters["t_f"] for p in one_by_one]
    assert "5 items: 5 converged" in repr(batch)


def test_plan_many_records_failed_items_and_goes_on():
    dem = rt.Terrain.from_array(np.zeros((21, 21)), 0.5, (-2.0, -5.0))
    starts = np.array([[0.0, 0.0, 0.0, 1.0], [50.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]])
    goals = np.array([[3.0, 1.0, 0.5, 1.0], [3.0, 1.0, 0.5, 1.0], [2.0, -1.0, -0.3, 1.0]])
    batch = rt.Planner(dem).plan_many(starts, goals)
    assert batch.status == ["converged", "error", "converged"]
    assert batch.plans[1] is None and "outside the terrain" in batch.errors[1]
    assert np.isnan(batch.parameters["t_f"][1]) and batch.iterations[1] == -1
    d = batch.to_dict()
    assert pickle.loads(pickle.dumps(d))["status"] == batch.status
    with pytest.raises(rt.RoughtrajInputError, match="3 rows but `goals` has 2"):
        rt.Planner(dem).plan_many(starts, goals[:2])
    with pytest.raises(rt.RoughtrajInputError, match="row 1"):
        rt.Planner(dem).plan_many(np.array([[0, 0, 0, 1.0], [0, np.nan, 0, 1.0]]), goals[:2])


def test_planners_pickle(planner):
    p = pickle.loads(pickle.dumps(planner))
    assert repr(p) == repr(planner) and p.options == planner.options
    assert p.plan(START, GOAL).parameters == planner.plan(START, GOAL).parameters


def longest_python_stall(call):
    """Runs `call` in a thread while this thread counts in pure Python; returns the longest gap
    between two counts while `call` ran, and how long it ran.

    If `call` held the GIL, this thread could not count at all while it runs (the gap would be
    the whole call); when it releases the GIL, the gaps stay at thread-switch scale."""
    started, done = threading.Event(), threading.Event()
    span = []

    def run():
        started.set()
        t0 = time.perf_counter()
        call()
        span.append((t0, time.perf_counter()))
        done.set()

    worker = threading.Thread(target=run)
    ticks = []
    worker.start()
    started.wait()
    while not done.is_set():
        ticks.append(time.perf_counter())
    worker.join()
    t0, t1 = span[0]
    inside = [t for t in ticks if t0 <= t <= t1]
    edges = [t0] + inside + [t1]
    return max(b - a for a, b in zip(edges, edges[1:])), t1 - t0


def test_plan_and_plan_many_release_the_gil(planner):
    stall, duration = longest_python_stall(lambda: [planner.plan(START, GOAL) for _ in range(10)])
    assert stall < 0.5 * duration, (stall, duration)
    stall, duration = longest_python_stall(lambda: planner.plan_many(START, GOALS * 2, threads=1))
    assert stall < 0.5 * duration, (stall, duration)


def test_plot_draws_both_solutions(demo, tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    ax = demo.plot()
    labels = [line.get_label() for line in ax.get_lines()]
    assert "3D solution" in labels and "2D solution on this terrain" in labels
    (x, y) = ax.get_lines()[0].get_data()
    assert x.tobytes() == demo.samples["x"].tobytes() and y.tobytes() == demo.samples["y"].tobytes()
    ax.figure.savefig(tmp_path / "plan.png")
    assert (tmp_path / "plan.png").stat().st_size > 1000
