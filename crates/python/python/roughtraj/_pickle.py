"""Unpickling helpers for the native classes (kept out of the public API)."""

#: Planners rebuilt in this process by unpickling (a Dask worker builds each scattered planner
#: once; the distributed tests check that through this counter).
BUILDS = 0


def planner(cls, terrain, vehicle, options):
    """Rebuilds a Planner: `cls(terrain, vehicle, **options)`."""
    global BUILDS
    BUILDS += 1
    return cls(terrain, vehicle, **options)


def builds():
    """How many planners this process has rebuilt by unpickling."""
    return BUILDS
