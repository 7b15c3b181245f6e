"""Terrain: specs, files, numpy arrays (dtypes, layouts, shapes, NaN), vectorised sampling."""

import math
import pickle

import numpy as np
import pytest

import roughtraj as rt

from conftest import CRATER, EXAMPLES


def test_crater_heights_match_the_closed_form(crater):
    # z = -D at the centre, the rim crest H at r = R, and -D + (D + H)(3u^2 - 2u^3) inside.
    assert crater.height(1.0, 0.5) == -1.5
    assert crater.height(1.0 + 4.5, 0.5) == pytest.approx(0.4, abs=1e-12)
    u = 2.0 / 4.5
    expected = -1.5 + (1.5 + 0.4) * (3 * u**2 - 2 * u**3)
    assert crater.height(3.0, 0.5) == pytest.approx(expected, abs=1e-12)
    assert crater.domain is None


def test_sample_is_the_scalar_height_and_keeps_the_shape(crater):
    xs, ys = np.meshgrid(np.linspace(-6, 8, 7), np.linspace(-5, 6, 5))
    h = crater.sample(xs, ys)
    assert h.shape == xs.shape and h.dtype == np.float64
    for x, y, z in zip(xs.ravel(), ys.ravel(), h.ravel()):
        assert z == crater.height(float(x), float(y))


def test_sample_gradient_matches_central_differences(crater):
    xs = np.array([2.0, 3.3, 5.2, -1.0])
    ys = np.array([0.5, 2.0, -0.7, 1.1])
    _, gx, gy = crater.sample(xs, ys, gradient=True)
    e = 1e-6
    fd_x = (crater.sample(xs + e, ys) - crater.sample(xs - e, ys)) / (2 * e)
    fd_y = (crater.sample(xs, ys + e) - crater.sample(xs, ys - e)) / (2 * e)
    np.testing.assert_allclose(gx, fd_x, atol=1e-7)
    np.testing.assert_allclose(gy, fd_y, atol=1e-7)


def test_bad_spec_is_a_value_error_naming_the_field():
    with pytest.raises(rt.RoughtrajInputError, match="radius") as e:
        rt.Terrain.from_spec({**CRATER, "radius": -1.0})
    assert isinstance(e.value, ValueError)
    with pytest.raises(ValueError, match="unknown field `radios`"):
        rt.Terrain.from_spec({**{k: v for k, v in CRATER.items() if k != "radius"}, "radios": 4})
    with pytest.raises(rt.RoughtrajInputError, match="finite"):
        rt.Terrain.from_spec({**CRATER, "depth": float("nan")})


def plane_grid(nrows=6, ncols=8, d=0.5, origin=(-1.0, 2.0)):
    ys = origin[1] + d * np.arange(nrows)
    xs = origin[0] + d * np.arange(ncols)
    X, Y = np.meshgrid(xs, ys)
    return 0.3 + 0.1 * X - 0.2 * Y, d, origin


@pytest.mark.parametrize("interpolation", ["bilinear", "bicubic"])
def test_array_grid_reproduces_a_plane_exactly(interpolation):
    heights, d, origin = plane_grid()
    t = rt.Terrain.from_array(heights, d, origin, interpolation=interpolation)
    assert t.domain == (-1.0, -1.0 + 7 * d, 2.0, 2.0 + 5 * d)
    # Interior points away from the edges (bicubic needs a 4x4 stencil).
    for x, y in [(0.1, 3.1), (0.77, 3.4), (1.3, 2.9)]:
        assert t.height(x, y) == pytest.approx(0.3 + 0.1 * x - 0.2 * y, abs=1e-12)
    _, gx, gy = t.sample([0.77], [3.4], gradient=True)
    assert gx[0] == pytest.approx(0.1, abs=1e-12) and gy[0] == pytest.approx(-0.2, abs=1e-12)


def test_north_first_rows_are_flipped():
    heights, d, origin = plane_grid()
    a = rt.Terrain.from_array(heights, d, origin)
    b = rt.Terrain.from_array(heights[::-1].copy(), d, origin, row_order="north_first")
    xs, ys = np.array([0.1, 0.9, 1.7]), np.array([2.6, 3.3, 4.1])
    assert a.sample(xs, ys).tobytes() == b.sample(xs, ys).tobytes()


def test_float32_int_and_non_contiguous_heights_are_read_exactly():
    heights, d, origin = plane_grid(nrows=8, ncols=12)
    h32 = heights.astype(np.float32)
    ref = rt.Terrain.from_array(h32.astype(np.float64), d, origin)
    xs, ys = np.array([0.4, 1.1, 2.3]), np.array([2.7, 3.2, 4.4])
    assert rt.Terrain.from_array(h32, d, origin).sample(xs, ys).tobytes() == ref.sample(xs, ys).tobytes()
    # Fortran order, a strided view and a big-endian copy all read the same values.
    for variant in (np.asfortranarray(heights), np.repeat(heights, 2, axis=1)[:, ::2], heights.astype(">f8")):
        t = rt.Terrain.from_array(variant, d, origin)
        assert t.sample(xs, ys).tobytes() == rt.Terrain.from_array(heights, d, origin).sample(xs, ys).tobytes()
    # A misaligned buffer (as unpickled from a network frame): offset by one byte.
    raw = b"\0" + heights.tobytes()
    misaligned = np.frombuffer(raw, dtype=np.float64, offset=1).reshape(heights.shape)
    assert not misaligned.flags.aligned
    t = rt.Terrain.from_array(misaligned, d, origin)
    assert t.sample(xs, ys).tobytes() == rt.Terrain.from_array(heights, d, origin).sample(xs, ys).tobytes()
    ints = np.arange(24, dtype=np.int32).reshape(4, 6)
    assert rt.Terrain.from_array(ints, 1.0).height(2.0, 1.0) == 8.0


def test_wrong_shapes_dtypes_and_infinities_are_input_errors():
    with pytest.raises(rt.RoughtrajInputError, match="2-D"):
        rt.Terrain.from_array(np.zeros(10), 1.0)
    with pytest.raises(rt.RoughtrajInputError, match="real numbers"):
        rt.Terrain.from_array(np.zeros((3, 3), dtype=complex), 1.0)
    with pytest.raises(rt.RoughtrajInputError, match="real numbers"):
        rt.Terrain.from_array(np.array([["a", "b"], ["c", "d"]]), 1.0)
    with pytest.raises(rt.RoughtrajInputError, match="at least 2"):
        rt.Terrain.from_array(np.zeros((1, 5)), 1.0)
    with pytest.raises(rt.RoughtrajInputError, match="infinite"):
        rt.Terrain.from_array(np.array([[0.0, np.inf], [0.0, 0.0]]), 1.0)
    with pytest.raises(rt.RoughtrajInputError, match="spacing"):
        rt.Terrain.from_array(np.zeros((3, 3)), -1.0)
    with pytest.raises(rt.RoughtrajInputError, match="cellsize"):
        rt.Terrain.from_array(np.zeros((3, 3)), "big")
    with pytest.raises(rt.RoughtrajInputError, match="same shape"):
        rt.Terrain.from_spec({"kind": "plane"}).sample(np.zeros(3), np.zeros(4))


def test_nan_and_nodata_heights_are_no_data_cells():
    heights = np.zeros((5, 5))
    heights[4, 4] = np.nan
    heights[0, 0] = -9999.0
    t = rt.Terrain.from_array(heights, 1.0, nodata=-9999.0, interpolation="bilinear")
    with pytest.raises(rt.RoughtrajInputError, match="no-data"):
        t.height(3.5, 3.5)
    with pytest.raises(rt.RoughtrajInputError, match="no-data"):
        t.height(0.5, 0.5)
    h = t.sample([3.5, 2.0, 10.0, np.nan], [3.5, 2.0, 1.0, 1.0])
    assert np.isnan(h[0]) and h[1] == 0.0 and np.isnan(h[2]) and np.isnan(h[3])
    with pytest.raises(rt.RoughtrajInputError, match="outside"):
        t.height(10.0, 1.0)


def test_esri_file_equals_the_same_array(tmp_path):
    heights, d, _ = plane_grid(nrows=5, ncols=7, d=0.25)
    heights = heights + 0.01 * np.sin(np.arange(35)).reshape(5, 7)  # not a plane
    path = tmp_path / "dem.asc"
    rows = "\n".join(" ".join(repr(float(v)) for v in row) for row in heights[::-1])
    path.write_text(
        f"ncols 7\nnrows 5\nxllcenter 10.0\nyllcenter -3.0\ncellsize {d}\nNODATA_value -9999\n{rows}\n"
    )
    from_file = rt.Terrain.from_file(path, interpolation="bilinear")
    from_array = rt.Terrain.from_array(heights, d, (10.0, -3.0), interpolation="bilinear")
    xs = 10.0 + np.array([0.1, 0.6, 1.2, 1.45])
    ys = -3.0 + np.array([0.05, 0.5, 0.8, 0.99])
    assert from_file.sample(xs, ys).tobytes() == from_array.sample(xs, ys).tobytes()
    assert from_file.domain == from_array.domain


def test_spec_and_grid_files_from_the_examples():
    hills = rt.Terrain.from_file(EXAMPLES / "hills.asc")
    assert hills.domain is not None
    x0, x1, y0, y1 = hills.domain
    assert math.isfinite(hills.height((x0 + x1) / 2, (y0 + y1) / 2))
    # A terrain spec file naming a grid relative to itself.
    spec = rt.Terrain.from_spec({"kind": "grid", "path": "hills.asc", "interpolation": "bilinear"}, EXAMPLES)
    assert spec.domain == hills.domain
    with pytest.raises(rt.RoughtrajInputError, match="unknown format|.toml or .json"):
        rt.Terrain.from_file(EXAMPLES / "nothing.xyz")
    with pytest.raises(rt.RoughtrajInputError):
        rt.Terrain.from_file(EXAMPLES / "missing.asc")


def test_terrains_pickle_and_repr(crater, tmp_path):
    heights, d, origin = plane_grid()
    for t in (crater, rt.Terrain.from_array(heights, d, origin), rt.Terrain.from_file(EXAMPLES / "hills.asc")):
        u = pickle.loads(pickle.dumps(t))
        assert repr(u) == repr(t)
        x0, x1, y0, y1 = t.domain or (-1, 1, -1, 1)
        xs = np.linspace(x0, x1, 9)[1:-1]
        ys = np.linspace(y0, y1, 9)[1:-1]
        assert u.sample(xs, ys).tobytes() == t.sample(xs, ys).tobytes()
    assert repr(crater).startswith("Terrain.from_spec(") and '"crater"' in repr(crater)
    assert crater.spec == CRATER
