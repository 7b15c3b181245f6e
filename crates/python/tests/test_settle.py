"""settle: closed forms on planes, the CLI's table, per-pose errors, dtype/shape checks, GIL."""

import csv
import math
import subprocess

import numpy as np
import pytest

import roughtraj as rt

from test_plan import longest_python_stall


def test_side_and_fore_slopes_give_the_closed_form_attitude(rocky7):
    # On a plane the settled rover is its flat-ground configuration rotated with the plane.
    flat = rt.settle(rt.Terrain.from_spec({"kind": "plane"}), rocky7, [[0.0, 0.0, 0.0]]).columns
    # A 10% slope rising along +y with the rover heading +x: left side up, roll = +atan(0.1).
    side = rt.Terrain.from_spec({"kind": "plane", "slope_y": 0.1})
    batch = rt.settle(side, rocky7, [[0.0, 0.0, 0.0], [3.0, -2.0, 0.0]])
    assert batch.ok.all() and batch.errors == [None, None]
    np.testing.assert_allclose(batch.columns["roll"], math.atan(0.1), atol=1e-9)
    np.testing.assert_allclose(batch.columns["pitch"], flat["pitch"][0], atol=1e-5)
    # Heading up a slope rising along +x: nose up, which is negative pitch.
    fore = rt.Terrain.from_spec({"kind": "plane", "slope_x": 0.1})
    c = rt.settle(fore, rocky7, np.array([[1.0, 1.0, 0.0]], dtype=np.float32)).columns
    assert c["pitch"][0] == pytest.approx(flat["pitch"][0] - math.atan(0.1), abs=1e-5)
    assert c["roll"][0] == pytest.approx(0.0, abs=1e-9)
    assert c["max_residual"][0] < 1e-3 and c["iterations"][0] >= 1


def test_columns_follow_the_cli_and_contacts_touch_the_ground(crater, rocky7):
    poses = np.column_stack([np.linspace(-2, 4, 7), np.linspace(0, 3, 7), np.linspace(-2, 2, 7)])
    batch = rt.settle(crater, rocky7, poses)
    cols = batch.columns
    wheels = [w.lower() for w in rocky7.wheel_names]
    expected = ["x", "y", "yaw", "z", "roll", "pitch", *rocky7.joint_names]
    expected += [f"{w}_{c}" for w in wheels for c in "xyz"] + ["max_residual", "iterations"]
    assert list(cols) == expected
    assert cols["iterations"].dtype == np.int64
    for w in wheels:
        h = crater.sample(cols[f"{w}_x"], cols[f"{w}_y"])
        assert np.max(np.abs(cols[f"{w}_z"] - h)) < 1e-3


def test_settle_equals_the_cli_bit_for_bit(cli, crater, rocky7, tmp_path):
    # Poses more than 0.25 m apart: the CLI cold-starts each, as `settle` does.
    poses = np.array([[0.0, 0.0, 0.3], [2.0, 1.0, -1.0], [4.0, -1.5, 2.5], [-3.0, 2.0, 0.0]])
    (tmp_path / "crater.toml").write_text(
        'kind = "crater"\ncx = 1.0\ncy = 0.5\nradius = 4.5\ndepth = 1.5\nrim_height = 0.4\nrim_width = 1.0\n'
    )
    with open(tmp_path / "poses.csv", "w") as f:
        f.write("x,y,yaw\n" + "".join(f"{x!r},{y!r},{yaw!r}\n" for x, y, yaw in poses.tolist()))
    subprocess.run(
        [cli, "settle", "--terrain", str(tmp_path / "crater.toml"), "--poses", str(tmp_path / "poses.csv"),
         "--out", str(tmp_path / "cli.csv")],
        check=True,
    )
    rt.settle(crater, rocky7, poses).to_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_text() == (tmp_path / "cli.csv").read_text()


def test_failed_poses_record_their_error_and_the_rest_go_on(rocky7, tmp_path):
    dem = rt.Terrain.from_array(np.zeros((11, 11)), 1.0)
    batch = rt.settle(dem, rocky7, [[5.0, 5.0, 0.0], [50.0, 5.0, 0.0], [0.0, 5.0, 0.0], [6.0, 4.0, 1.0]])
    assert batch.ok.tolist() == [True, False, False, True]
    assert "off the map" in batch.errors[1] and "terrain" in batch.errors[2]
    assert np.isnan(batch.columns["z"][1]) and batch.columns["iterations"][1] == -1
    assert repr(batch) == "SettleBatch(4 poses: 2 settled, 2 failed)"
    batch.to_csv(tmp_path / "s.csv")
    with open(tmp_path / "s.csv") as f:
        rows = list(csv.DictReader(f))
    assert [bool(r["error"]) for r in rows] == [False, True, True, False]


def test_bad_poses_are_input_errors(crater, rocky7):
    with pytest.raises(rt.RoughtrajInputError, match=r"\(N, 3\)"):
        rt.settle(crater, rocky7, np.zeros((4, 2)))
    with pytest.raises(rt.RoughtrajInputError, match="row 1"):
        rt.settle(crater, rocky7, [[0.0, 0.0, 0.0], [0.0, np.nan, 0.0]])
    with pytest.raises(rt.RoughtrajInputError, match="real numbers"):
        rt.settle(crater, rocky7, np.zeros((2, 3), dtype=complex))
    with pytest.raises(rt.RoughtrajInputError, match="threads"):
        rt.settle(crater, rocky7, np.zeros((2, 3)), threads=0)


def test_thread_counts_and_layouts_give_identical_results(crater, rocky7):
    rng = np.random.default_rng(7)
    poses = np.column_stack([rng.uniform(-4, 6, 64), rng.uniform(-4, 5, 64), rng.uniform(-3, 3, 64)])
    one = rt.settle(crater, rocky7, poses, threads=1).columns
    two = rt.settle(crater, rocky7, np.asfortranarray(poses), threads=2).columns
    rev = rt.settle(crater, rocky7, poses[::-1], threads=2).columns
    for k in one:
        assert one[k].tobytes() == two[k].tobytes(), k
        assert one[k].tobytes() == rev[k][::-1].tobytes(), k


def test_settle_releases_the_gil(crater, rocky7):
    poses = np.column_stack([np.linspace(-3, 5, 3000), np.zeros(3000), np.zeros(3000)])
    stall, duration = longest_python_stall(lambda: rt.settle(crater, rocky7, poses, threads=1))
    assert stall < 0.5 * duration, (stall, duration)
