"""Hazards in Python: the hazard columns and report of a plan equal the CLI's, vehicle limits
(presets, files, with_limits), and `reject_hazards` raising HazardError with the sample."""

import csv
import json
import pickle
import subprocess

import numpy as np
import pytest

import roughtraj as rt

from conftest import EXAMPLES, GOAL, REPO, START

HAZARD_COLUMNS = ["stability_margin", "clearance", "joint_margin", "lifted_wheels", "hazard_flags"]


@pytest.fixture(scope="module")
def demo(planner):
    return planner.plan(START, GOAL)


def tight_vehicle_file(tmp_path, limits: str):
    """Rocky 7's vehicle file with a `[limits]` table (as a user would write one)."""
    text = (REPO / "vehicles" / "rocky7.toml").read_text()
    assert "\n[limits]" not in text  # Rocky 7 has no limits of its own (only a comment)
    path = tmp_path / "rocky7-tight.toml"
    path.write_text(text + "\n[limits]\n" + limits + "\n")
    return path


def test_plan_samples_end_with_the_hazard_columns_of_the_cli_csv(cli, demo, rocky7, tmp_path):
    s = demo.samples
    wheels = [w.lower() for w in rocky7.wheel_names]
    assert list(s)[-len(HAZARD_COLUMNS) - len(wheels):] == HAZARD_COLUMNS + [f"{w}_gap" for w in wheels]
    out = tmp_path / "crater.csv"
    subprocess.run([cli, "plan", str(EXAMPLES / "crater.toml"), "--out", str(out)], check=True, capture_output=True)
    with open(out) as f:
        header = next(csv.reader(f))
    assert header == list(s)  # the same columns, in the same order
    table = np.genfromtxt(out, delimiter=",", skip_header=1)
    for k, name in enumerate(header):
        np.testing.assert_array_equal(table[:, k], s[name], err_msg=name)  # bit for bit
    # Rocky 7 has no limits: nothing is flagged, every wheel is on the ground.
    assert np.all(s["hazard_flags"] == 0) and np.all(s["lifted_wheels"] == 0)
    # The stability margin and the clearance are those of the report's worst sample.
    worst = demo.report["hazards"]["worst"]
    k = worst["stability_margin"]["worst"]["sample"]
    assert s["stability_margin"][k] == worst["stability_margin"]["worst"]["value"] == s["stability_margin"].min()
    assert s["clearance"].min() == worst["clearance"]["worst"]["value"]


def test_crater_hazard_summary_equals_the_clis_json(cli, demo):
    out = subprocess.run(
        [cli, "plan", str(EXAMPLES / "crater.toml"), "--json"], capture_output=True, text=True, check=True
    )
    theirs = json.loads(out.stdout)["hazards"]
    ours = demo.report["hazards"]
    assert ours == theirs
    assert set(ours["worst"]) == {"roll", "pitch", "stability_margin", "clearance", "joint_margin", "lifted_wheels"}
    assert ours["violations"] == [] and ours["reject_hazards"] is False
    # docs/hazards.md's figures for the crater.
    w = ours["worst"]
    assert w["roll"]["worst"]["value"] == pytest.approx(0.322, abs=5e-4)
    assert w["pitch"]["worst"]["value"] == pytest.approx(0.488, abs=5e-4)
    assert w["stability_margin"]["worst"]["value"] == pytest.approx(0.441, abs=5e-4)
    # |pitch| is the largest |pitch| of the samples.
    assert w["pitch"]["worst"]["value"] == np.max(np.abs(demo.samples["pitch"]))


def test_vehicle_exposes_presets_limits_and_body():
    presets = rt.Vehicle.presets()
    assert presets[0] == "rocky7" and {"osr", "curiosity", "husky"} <= set(presets)
    for name in presets:
        v = rt.Vehicle.preset(name)
        assert v.name and set(v.limits) == {
            "max_roll_rad", "max_pitch_rad", "min_stability_margin_rad", "min_clearance_m", "min_joint_margin_rad"
        }
        assert v.body["mass_kg"] > 0 and len(v.body["com_m"]) == 3
    assert all(x is None for x in rt.Vehicle.preset("rocky7").limits.values())
    # Curiosity's file has limits (vehicles/curiosity.toml).
    assert rt.Vehicle.preset("curiosity").limits["max_pitch_rad"] == pytest.approx(0.5236)
    assert rt.Vehicle.preset("rocky7").body["mass_kg"] == 14.0


def test_with_limits_is_checked_and_survives_pickling():
    v = rt.Vehicle.preset("rocky7").with_limits(max_pitch_rad=0.2)
    assert v.limits["max_pitch_rad"] == 0.2 and v.limits["max_roll_rad"] is None
    assert pickle.loads(pickle.dumps(v)).limits == v.limits
    with pytest.raises(rt.RoughtrajInputError, match="max_pitch_rad"):
        rt.Vehicle.preset("rocky7").with_limits(max_pitch_rad=-1.0)
    with pytest.raises(rt.RoughtrajInputError, match="unknown field"):
        rt.Vehicle.preset("rocky7").with_limits(max_pich_rad=0.2)


def test_a_tight_limits_vehicle_file_raises_hazard_error_with_the_sample(crater, tmp_path, cli):
    path = tight_vehicle_file(tmp_path, "max_pitch_rad = 0.2")
    vehicle = rt.Vehicle.from_file(path)
    assert vehicle.limits["max_pitch_rad"] == 0.2
    # Without reject_hazards the violation is reported and flagged, not raised.
    plan = rt.Planner(crater, vehicle).plan(START, GOAL)
    assert plan.converged
    (violation,) = plan.report["hazards"]["violations"]
    assert violation["measure"] == "pitch"
    flagged = plan.samples["hazard_flags"] == 2  # bit 2: pitch
    np.testing.assert_array_equal(flagged, np.abs(plan.samples["pitch"]) > 0.2)
    # With it, the plan is refused at the first sample beyond the limit.
    with pytest.raises(rt.HazardError) as e:
        rt.Planner(crater, vehicle, reject_hazards=True).plan(START, GOAL)
    err = e.value
    assert isinstance(err, rt.RoughtrajPlanError) and not isinstance(err, rt.NotConvergedError)
    first = int(np.argmax(np.abs(plan.samples["pitch"]) > 0.2))
    assert err.sample == first and err.measure == "pitch" and err.limit == 0.2
    assert err.value == abs(plan.samples["pitch"][first]) and err.value > 0.2
    assert err.t_s == plan.samples["t"][first]
    assert (err.x_m, err.y_m) == (plan.samples["x"][first], plan.samples["y"][first])
    assert err.violations == plan.report["hazards"]["violations"]
    assert f"at sample {first} " in str(err) and "max allowed 0.2000 rad" in str(err)
    assert not err.plan.converged and err.plan.report["failure"] == str(err)
    # The CLI refuses it the same way (exit code 3, the same message).
    scenario = tmp_path / "crater-tight.toml"
    text = (EXAMPLES / "crater.toml").read_text()
    text = text.replace('preset = "rocky7"', f'file = "{path}"')
    text = text.replace("[solver]", "[solver]\nreject_hazards = true") if "[solver]" in text else text + "\n[solver]\nreject_hazards = true\n"
    scenario.write_text(text)
    out = subprocess.run([cli, "plan", str(scenario), "--json"], capture_output=True, text=True)
    assert out.returncode == 3, out.stderr
    assert json.loads(out.stdout)["failure"] == str(err)


def test_plan_many_marks_rejected_items_and_reports_worst_hazards(crater):
    vehicle = rt.Vehicle.preset("rocky7").with_limits(max_pitch_rad=0.2)
    starts = [START, START]
    goals = [GOAL, {"x": 1.0, "y": 0.0, "yaw": 0.0, "v": 1.0}]  # the second stays on the crater floor
    batch = rt.Planner(crater, vehicle, reject_hazards=True).plan_many(starts, goals, threads=1)
    assert batch.status[0] == "rejected" and "pitch" in batch.errors[0]
    assert batch.plans[0] is not None and not batch.converged[0]
    lenient = rt.Planner(crater, vehicle).plan_many(starts, goals, threads=1)
    assert lenient.status[0] == "converged" and lenient.violations[0] == 1
    for name, values in lenient.hazards.items():
        assert values[0] == lenient.plans[0].report["hazards"]["worst"][name]["worst"]["value"], name
    assert batch.status[1] == ("rejected" if lenient.violations[1] > 0 else "converged")
    assert "rejected" in repr(batch)
    d = batch.to_dict()
    assert list(d["violations"]) == list(batch.violations) and set(d["hazards"]) == set(batch.hazards)
