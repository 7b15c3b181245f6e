"""Type stubs of the native module roughtraj._roughtraj (see the Rust crate crates/python)."""

from os import PathLike
from typing import Any, Literal, Mapping, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

_Path = str | PathLike[str]
_Pose = Mapping[str, float] | Sequence[float] | npt.ArrayLike
_Interpolation = Literal["bicubic", "bilinear"]

class RoughtrajInputError(ValueError):
    """Bad input (a spec field, an array's shape or dtype, a non-finite number, a file)."""

class RoughtrajPlanError(RuntimeError):
    """A plan could not be computed (off the map, no initial guess, forward model failed)."""

class NotConvergedError(RoughtrajPlanError):
    """The solve missed a tolerance; ``plan`` is the best iterate."""

    plan: Plan

class HazardError(RoughtrajPlanError):
    """``reject_hazards`` refused a plan beyond the vehicle's hazard limits. The first violating
    sample along the trajectory (None when the hazards could not be evaluated)."""

    plan: Plan
    sample: int | None
    t_s: float | None
    x_m: float | None
    y_m: float | None
    measure: Literal["roll", "pitch", "stability_margin", "clearance", "joint_margin"] | None
    value: float | None
    limit: float | None
    violations: list[dict[str, Any]]

class LatticeError(RoughtrajInputError):
    """A lattice or lookup-table spec that cannot be built or solved; mismatched shards."""

class Terrain:
    """A height field z = h(x, y) (world frame, metres). Immutable, thread-safe, picklable."""

    @staticmethod
    def from_spec(spec: Mapping[str, Any], base_dir: _Path | None = None) -> Terrain:
        """A terrain from a scenario file's ``[terrain]`` table (``kind`` = plane, wave, bump,
        crater, sum, grid, transformed); grid paths relative to ``base_dir``."""
    @staticmethod
    def from_file(path: _Path, interpolation: _Interpolation = "bicubic") -> Terrain:
        """A spec file (.toml/.json) or a grid file (.asc ESRI ASCII, .tif/.tiff GeoTIFF)."""
    @staticmethod
    def from_array(
        heights: npt.ArrayLike,
        cellsize: float | tuple[float, float],
        origin: tuple[float, float] = (0.0, 0.0),
        interpolation: _Interpolation = "bicubic",
        nodata: float | None = None,
        edge_mode: Literal["error", "clamp"] = "error",
        row_order: Literal["south_first", "north_first"] = "south_first",
    ) -> Terrain:
        """A DEM: ``heights[row, col]`` at x = origin[0] + col*dx, y = origin[1] + row*dy."""
    def height(self, x: float, y: float) -> float:
        """h(x, y) in metres; raises RoughtrajInputError off the map or in no-data."""
    def sample(
        self, xs: npt.ArrayLike, ys: npt.ArrayLike, gradient: bool = False
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Heights (and with ``gradient``, dh/dx, dh/dy) at many points; NaN where undefined."""
    @property
    def domain(self) -> tuple[float, float, float, float] | None:
        """(x_min, x_max, y_min, y_max) in metres, or None for the whole plane."""
    @property
    def spec(self) -> dict[str, Any] | None:
        """The spec dict of a terrain made from one."""

class Vehicle:
    """Suspension, contact model, actuator dynamics and slip, simulation settings."""

    @staticmethod
    def preset(name: str = "rocky7", **fields: Any) -> Vehicle:
        """A preset with any ``[vehicle]`` field: contact, actuation, simulation, settle."""
    @staticmethod
    def from_spec(spec: Mapping[str, Any], limits: Mapping[str, float] | None = None) -> Vehicle:
        """A vehicle from a scenario file's ``[vehicle]`` table (``limits`` replaces its hazard
        limits)."""
    @staticmethod
    def from_file(path: _Path) -> Vehicle:
        """A vehicle description (.toml/.json with ``[suspension]``, ``[limits]``, ...) or a
        file holding ``[vehicle]`` fields."""
    @staticmethod
    def presets() -> list[str]:
        """The preset names: rocky7, osr, curiosity, husky."""
    def with_limits(self, **limits: float) -> Vehicle:
        """This vehicle with other hazard limits (max_roll_rad, max_pitch_rad,
        min_stability_margin_rad, min_clearance_m, min_joint_margin_rad; omitted = unlimited)."""
    @property
    def limits(self) -> dict[str, float | None]:
        """The hazard limits (None = not limited)."""
    @property
    def body(self) -> dict[str, Any]:
        """mass_kg, com_m (body frame), collision_boxes: the hazard measures' body."""
    @property
    def name(self) -> str: ...
    @property
    def spec(self) -> dict[str, Any]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def wheel_names(self) -> list[str]: ...

class Plan:
    """One plan: trajectory samples, control parameters, report."""

    @property
    def converged(self) -> bool: ...
    @property
    def failure(self) -> str | None: ...
    @property
    def samples(self) -> dict[str, np.ndarray]:
        """The CSV's columns (t, x, y, z, roll, pitch, yaw, v_cmd, omega_cmd, v, omega, joints,
        contact points, then stability_margin, clearance, joint_margin, lifted_wheels,
        hazard_flags and each wheel's gap) as 1-D float64 arrays."""
    @property
    def flat_samples(self) -> dict[str, np.ndarray] | None:
        """The 2D (flat-ground) solution driven on this terrain."""
    @property
    def report(self) -> dict[str, Any]:
        """The CLI's JSON report."""
    @property
    def parameters(self) -> dict[str, float]:
        """a, b, c, (d), t_f, v0, omega0."""
    @property
    def terminal_error(self) -> dict[str, float]: ...
    @property
    def iterations(self) -> int: ...
    def to_csv(self, path: _Path) -> None: ...
    def to_json(self, path: _Path) -> None: ...
    def plot(self, ax: Any = None) -> Any:
        """Draws the plan with matplotlib; returns the axes."""

class PlanBatch:
    """Results of ``Planner.plan_many`` in input order."""

    @property
    def plans(self) -> list[Plan | None]: ...
    @property
    def status(self) -> list[Literal["converged", "not_converged", "rejected", "error"]]: ...
    @property
    def errors(self) -> list[str | None]: ...
    @property
    def converged(self) -> np.ndarray: ...
    @property
    def iterations(self) -> np.ndarray: ...
    @property
    def position_error_m(self) -> np.ndarray: ...
    @property
    def arc_length_m(self) -> np.ndarray: ...
    @property
    def solve_time_ms(self) -> np.ndarray: ...
    @property
    def parameters(self) -> dict[str, np.ndarray]: ...
    @property
    def terminal_error(self) -> dict[str, np.ndarray]: ...
    @property
    def hazards(self) -> dict[str, np.ndarray]:
        """Worst value of each hazard measure per item (NaN without hazards)."""
    @property
    def violations(self) -> np.ndarray:
        """Violated hazard limits per item (-1 without hazards)."""
    def to_dict(self) -> dict[str, Any]: ...
    def __len__(self) -> int: ...
    def __getitem__(self, index: int) -> Plan | None: ...

class Planner:
    """Plans trajectories for a vehicle on a terrain; ``options`` are ``[solver]`` fields."""

    def __init__(self, terrain: Terrain, vehicle: Vehicle | None = None, **options: Any) -> None: ...
    def plan(self, start: _Pose, goal: _Pose) -> Plan:
        """Raises NotConvergedError (with ``.plan``), RoughtrajPlanError, RoughtrajInputError."""
    def plan_many(
        self, starts: _Pose | Sequence[Mapping[str, float]], goals: _Pose | Sequence[Mapping[str, float]],
        threads: int | None = None,
    ) -> PlanBatch:
        """Many plans in parallel (GIL released); per-item status."""
    @staticmethod
    def _problems(starts: Any, goals: Any, n: int | None = None) -> tuple[np.ndarray, np.ndarray]: ...
    @property
    def terrain(self) -> Terrain: ...
    @property
    def vehicle(self) -> Vehicle: ...
    @property
    def options(self) -> dict[str, Any]: ...

class Scenario:
    """A scenario file: terrain, vehicle, start, goal, solver options."""

    @staticmethod
    def from_file(path: _Path) -> Scenario: ...
    @staticmethod
    def crater_demo() -> Scenario: ...
    @property
    def terrain(self) -> Terrain: ...
    @property
    def vehicle(self) -> Vehicle: ...
    @property
    def start(self) -> dict[str, float]: ...
    @property
    def goal(self) -> dict[str, float]: ...
    @property
    def options(self) -> dict[str, Any]: ...
    def planner(self) -> Planner: ...
    def plan(self) -> Plan: ...

class SettleBatch:
    """Results of ``settle`` in input order."""

    @property
    def columns(self) -> dict[str, np.ndarray]: ...
    @property
    def ok(self) -> np.ndarray: ...
    @property
    def errors(self) -> list[str | None]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_csv(self, path: _Path) -> None: ...
    def __len__(self) -> int: ...

def settle(
    terrain: Terrain, vehicle: Vehicle | None, poses: npt.ArrayLike, threads: int | None = None
) -> SettleBatch:
    """Settles the suspension at (N, 3) poses (x, y, yaw) in parallel (GIL released)."""

class LatticeProblem:
    """A lattice spec (``roughtraj lattice``'s file) with its vehicle and models built."""

    @staticmethod
    def from_spec(spec: Mapping[str, Any], base_dir: _Path | None = None) -> LatticeProblem: ...
    @staticmethod
    def from_file(path: _Path) -> LatticeProblem: ...
    @property
    def spec(self) -> dict[str, Any]: ...
    @property
    def headings(self) -> np.ndarray: ...
    @property
    def has_terrain(self) -> bool: ...
    @property
    def flat_jobs(self) -> int: ...
    def run(self, shard: tuple[int, int] | str | None = None, threads: int | None = None) -> LatticeResult:
        """The lattice (flat), the terrain-aware set, or one shard (GIL released)."""
    def merge(self, shards: Sequence[LatticeResult | str | _Path], threads: int | None = None) -> LatticeResult:
        """Merges shards (results, shard JSON text, or shard files) bit for bit."""
    def lookup_table(self, threads: int | None = None) -> LookupTable:
        """The table over the spec's [lut] axes (flat ground)."""

class LatticeResult:
    """A flat lattice, a terrain-aware set, or one shard of a run."""

    @property
    def kind(self) -> Literal["flat", "terrain", "shard"]: ...
    @property
    def primitives(self) -> dict[str, np.ndarray | list[str]]:
        """The flat CSV's columns, one entry per primitive."""
    @property
    def poses(self) -> list[np.ndarray]:
        """(M, 3) poses (x, y, yaw) relative to each primitive's start."""
    @property
    def rows(self) -> dict[str, np.ndarray | list[str]] | None:
        """The terrain CSV's columns (terrain sets)."""
    @property
    def headings(self) -> np.ndarray: ...
    @property
    def stats(self) -> dict[str, Any]: ...
    def to_nav2(self, date: str | None = None) -> str: ...
    def to_sbpl(self) -> str: ...
    def to_csv(self) -> str: ...
    def to_json(self) -> str: ...
    def write(self, path: _Path, format: Literal["nav2", "sbpl", "csv", "json"] | None = None, date: str | None = None) -> None: ...
    def __len__(self) -> int: ...

class LookupTable:
    """Solved flat goals over (x, y, yaw, v0, omega0), for ``roughtraj plan --lut``."""

    @staticmethod
    def from_file(path: _Path) -> LookupTable: ...
    @property
    def nodes(self) -> dict[str, np.ndarray | list[str]]: ...
    @property
    def parameters(self) -> list[str]: ...
    @property
    def stats(self) -> dict[str, Any]: ...
    def to_json(self) -> str: ...
    def to_csv(self) -> str: ...
    def write(self, path: _Path) -> None: ...
    def __len__(self) -> int: ...
