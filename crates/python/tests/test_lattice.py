"""Lattices and lookup tables from Python: the same files as `roughtraj lattice`, primitives as
numpy columns, shards merged bit for bit, typed errors."""

import csv
import io
import json
import os
import pickle
import subprocess

import numpy as np
import pytest

import roughtraj as rt

# The lattice crate's doc example: 8 uniform headings on a 0.25 m grid (a quick flat build).
SPEC = {
    "grid": {"resolution_m": 0.25},
    "headings": {"kind": "uniform", "count": 8},
    "ends": {"kind": "band", "min_radius_m": 0.9, "max_radius_m": 1.3, "max_heading_change_rad": 0.8},
    "filters": {"max_per_heading": 9},  # SBPL needs as many primitives for every heading
    "motion": {"start_speed_m_s": 0.5},
}
SPEC_TOML = """
[grid]
resolution_m = 0.25
[headings]
kind = "uniform"
count = 8
[ends]
kind = "band"
min_radius_m = 0.9
max_radius_m = 1.3
max_heading_change_rad = 0.8
[filters]
max_per_heading = 9
[motion]
start_speed_m_s = 0.5
"""
DATE = "1970-01-01"  # SOURCE_DATE_EPOCH=0 for the CLI


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("lattice") / "spec.toml"
    path.write_text(SPEC_TOML)
    return path


@pytest.fixture(scope="module")
def problem():
    return rt.LatticeProblem.from_spec(SPEC)


@pytest.fixture(scope="module")
def lattice(problem):
    return problem.run()


def run_cli(cli, *args):
    env = {**os.environ, "SOURCE_DATE_EPOCH": "0"}
    return subprocess.run([cli, "lattice", *map(str, args)], check=True, capture_output=True, text=True, env=env)


def test_nav2_sbpl_and_csv_equal_the_clis_files(cli, spec_file, lattice, tmp_path):
    assert lattice.kind == "flat" and len(lattice) > 0
    for name, text in [
        ("out.json", lattice.to_nav2(date=DATE)),
        ("out.mprim", lattice.to_sbpl()),
        ("out.csv", lattice.to_csv()),
    ]:
        run_cli(cli, spec_file, "--out", tmp_path / name)
        assert (tmp_path / name).read_text() == text, name
        # write() picks the format from the extension, as the CLI does.
        lattice.write(tmp_path / f"py-{name}", date=DATE)
        assert (tmp_path / f"py-{name}").read_text() == text, name
    nav2 = json.loads(lattice.to_nav2(date=DATE))
    assert len(nav2["lattice_metadata"]["heading_angles"]) == 8
    assert nav2["lattice_metadata"]["number_of_trajectories"] == len(lattice) == len(nav2["primitives"])


def test_primitives_are_numpy_columns_of_the_csv(lattice, problem):
    p = lattice.primitives
    rows = list(csv.reader(io.StringIO(lattice.to_csv())))
    assert list(p) == rows[0]
    n = len(lattice)
    assert len(rows) == n + 1
    for k, name in enumerate(rows[0]):
        col = p[name]
        if isinstance(col, np.ndarray):
            assert col.dtype == np.float64 and col.shape == (n,)
            np.testing.assert_array_equal(col, [float(r[k]) if r[k] else np.nan for r in rows[1:]])
        else:
            assert col == [r[k] for r in rows[1:]]
    # Every heading has primitives; the poses end exactly on the grid at the end cell.
    counts = np.bincount(p["start_angle_index"].astype(int), minlength=8)
    assert np.all(counts >= 1)
    assert len(lattice.poses) == n
    doc = json.loads(lattice.to_json())
    for pose, prim in zip(lattice.poses, doc["lattice"]["primitives"]):
        assert pose.shape[1] == 3 and pose.dtype == np.float64
        np.testing.assert_array_equal(pose, np.array(prim["poses"]))
        assert pose[-1, 0] == prim["end_cell"][0] * 0.25 and pose[-1, 1] == prim["end_cell"][1] * 0.25
    np.testing.assert_array_equal(lattice.headings, problem.headings)
    assert lattice.stats["kept"] > 0
    with pytest.raises(TypeError, match="to_json"):
        pickle.dumps(lattice)


def test_shards_merge_to_the_unsharded_lattice_bit_for_bit(cli, spec_file, problem, lattice, tmp_path):
    parts = [problem.run(shard=(i, 2), threads=1) for i in range(2)]
    assert [p.kind for p in parts] == ["shard", "shard"]
    assert sum(len(p) for p in parts) == problem.flat_jobs
    merged = problem.merge([pickle.loads(pickle.dumps(p)) for p in parts])
    assert merged.to_json() == lattice.to_json()
    # Shard files written by the CLI merge the same (and ours merge in the CLI).
    run_cli(cli, spec_file, "--shard", "0/2", "--out", tmp_path / "s0.json")
    (tmp_path / "s1.json").write_text(problem.run(shard="1/2").to_json())
    assert problem.merge([tmp_path / "s0.json", str(tmp_path / "s1.json")]).to_json() == lattice.to_json()
    run_cli(cli, spec_file, "--merge", tmp_path / "s0.json", "--merge", tmp_path / "s1.json", "--out", tmp_path / "m.csv")
    assert (tmp_path / "m.csv").read_text() == lattice.to_csv()
    with pytest.raises(rt.LatticeError, match="missing"):
        problem.merge(parts[:1])
    with pytest.raises(rt.LatticeError, match="merge the shards"):
        parts[0].to_csv()


def test_problem_from_file_and_pickle_equal_from_spec(spec_file, problem, lattice):
    again = rt.LatticeProblem.from_file(spec_file)
    assert again.spec == problem.spec and again.flat_jobs == problem.flat_jobs
    clone = pickle.loads(pickle.dumps(problem))
    assert clone.spec == problem.spec
    assert "8 headings" in repr(problem) and "flat" in repr(lattice)


def test_lattice_errors_are_typed():
    with pytest.raises(rt.RoughtrajInputError, match="unknown field `resolution`"):
        rt.LatticeProblem.from_spec({**SPEC, "grid": {"resolution": 0.25}})
    with pytest.raises(rt.LatticeError, match="resolution_m"):
        rt.LatticeProblem.from_spec({**SPEC, "grid": {"resolution_m": -1.0}})
    assert issubclass(rt.LatticeError, rt.RoughtrajInputError) and issubclass(rt.LatticeError, ValueError)
    with pytest.raises(rt.RoughtrajInputError, match="shard"):
        rt.LatticeProblem.from_spec(SPEC).run(shard="two")
    with pytest.raises(rt.RoughtrajInputError, match="format"):
        rt.LatticeProblem.from_spec(SPEC).run(threads=1).write("x.txt")


def test_lookup_table_equals_the_clis(cli, tmp_path):
    toml = SPEC_TOML + """
[lut]
x_m = { min = 2.0, max = 3.0, count = 2 }
y_m = { min = -1.0, max = 1.0, count = 3 }
yaw_rad = { min = -0.5, max = 0.5, count = 3 }
symmetry_checks = 2
"""
    spec = tmp_path / "lut.toml"
    spec.write_text(toml)
    table = rt.LatticeProblem.from_file(spec).lookup_table()
    assert len(table) == 18 and table.stats["converged"] == 18
    run_cli(cli, spec, "--format", "lut", "--out", tmp_path / "cli.json")
    assert (tmp_path / "cli.json").read_text() == table.to_json()
    nodes = table.nodes
    assert set(nodes["x_m"].tolist()) == {2.0, 3.0} and set(nodes["y_m"].tolist()) == {-1.0, 0.0, 1.0}
    assert table.parameters[-1] == "t_f_s" and np.all(nodes["t_f_s"] > 0)
    table.write(tmp_path / "py.json")
    assert rt.LookupTable.from_file(tmp_path / "py.json").to_json() == table.to_json()
