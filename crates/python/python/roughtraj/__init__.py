"""roughtraj: trajectory generation for wheeled robots on rough terrain.

Given a start and a goal posture, a terrain whose 3D shape is known and a vehicle model,
roughtraj finds the controls -- a cubic yaw-rate polynomial w(t) = w0 + a t + b t^2 + c t^3 and
a linear speed profile v(t) = v0 + d t over a duration t_f -- whose *predicted* motion ends at
the goal, through terrain-following suspension, actuator dynamics and wheel slip (Howard &
Kelly, "Trajectory Generation on Rough Terrain Considering Actuator Dynamics").

>>> import roughtraj as rt
>>> terrain = rt.Terrain.from_spec({"kind": "crater", "cx": 1.0, "cy": 0.5, "radius": 4.5,
...                                 "depth": 1.5, "rim_height": 0.4, "rim_width": 1.0})
>>> planner = rt.Planner(terrain, rt.Vehicle.preset("rocky7"))
>>> plan = planner.plan({"x": 0, "y": 0, "yaw": 0, "v": 1.0},
...                     {"x": 3.0, "y": 5.0, "yaw": 1.0, "v": 1.0})
>>> plan.converged, plan.iterations
(True, 3)

Conventions (SI units; world z up; body x forward, y left; yaw-pitch-roll Z-Y-X Euler angles,
positive pitch = nose down, positive roll = left side up) are those of the Rust library's
docs/conventions.md. Hazards along a plan (tip-over margin, clearance, joint margins) are in
``plan.samples`` and ``plan.report["hazards"]``; ``Planner(..., reject_hazards=True)`` refuses a
plan beyond the vehicle's limits with ``HazardError``. Motion-primitive lattices (Nav2, SBPL)
and lookup tables: ``LatticeProblem``. Batches: ``Planner.plan_many``, ``settle``; on a Dask
cluster: ``roughtraj.distributed``.
"""

from ._roughtraj import (
    HazardError,
    LatticeError,
    LatticeProblem,
    LatticeResult,
    LookupTable,
    NotConvergedError,
    Plan,
    PlanBatch,
    Planner,
    RoughtrajInputError,
    RoughtrajPlanError,
    Scenario,
    SettleBatch,
    Terrain,
    Vehicle,
    __version__,
    settle,
)

__all__ = [
    "HazardError",
    "LatticeError",
    "LatticeProblem",
    "LatticeResult",
    "LookupTable",
    "NotConvergedError",
    "Plan",
    "PlanBatch",
    "Planner",
    "RoughtrajInputError",
    "RoughtrajPlanError",
    "Scenario",
    "SettleBatch",
    "Terrain",
    "Vehicle",
    "__version__",
    "settle",
]
