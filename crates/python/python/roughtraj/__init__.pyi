from ._roughtraj import (
    HazardError as HazardError,
    LatticeError as LatticeError,
    LatticeProblem as LatticeProblem,
    LatticeResult as LatticeResult,
    LookupTable as LookupTable,
    NotConvergedError as NotConvergedError,
    Plan as Plan,
    PlanBatch as PlanBatch,
    Planner as Planner,
    RoughtrajInputError as RoughtrajInputError,
    RoughtrajPlanError as RoughtrajPlanError,
    Scenario as Scenario,
    SettleBatch as SettleBatch,
    Terrain as Terrain,
    Vehicle as Vehicle,
    __version__ as __version__,
    settle as settle,
)

__all__: list[str]
