"""`Plan.plot()`: a matplotlib figure of a plan (matplotlib is optional)."""

from __future__ import annotations

import numpy as np


def plot_plan(plan, ax=None):
    """Draws the 2D solution driven on the terrain and the 3D solution, over the height map."""
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "Plan.plot() needs matplotlib: pip install matplotlib (or roughtraj[plot])"
        ) from e
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    s = plan.samples
    flat = plan.flat_samples
    report = plan.report
    xs = [s["x"]] + ([flat["x"]] if flat is not None else [])
    ys = [s["y"]] + ([flat["y"]] if flat is not None else [])
    ax.plot(s["x"], s["y"], color="tab:blue", label="3D solution")
    if flat is not None:
        ax.plot(flat["x"], flat["y"], color="tab:red", ls="--", label="2D solution on this terrain")
    goal = report["goal"]
    start = report["start"]
    ax.plot([start["x"]], [start["y"]], "ko", label="start")
    ax.plot([goal["x"]], [goal["y"]], "k*", ms=12, label="goal")
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    pad = 1.0
    ax.set_xlim(np.nanmin(x) - pad, np.nanmax(x) + pad)
    ax.set_ylim(np.nanmin(y) - pad, np.nanmax(y) + pad)
    ax.legend(loc="best")
    ax.set_title(
        f"converged: {plan.converged}, {plan.iterations} iterations, "
        f"error {report['position_error_m']:.1e} m"
    )
    return ax
