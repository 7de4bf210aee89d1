"""Pictures of a walk: the path of the body, the footprints, the start and the end.

:func:`plot_walk` draws a :class:`topo.physics.locomotion.WalkRun` seen from above:
the mechanism where it started and where it ended, the path of the body's
reference point with a dot at the start of each cycle, and every footprint
(an anchor laid at touchdown) coloured by foot. Matplotlib's Agg backend; no window opens.
"""

from __future__ import annotations

import os

import numpy as np

from topo.model import Mechanism
from topo.physics.locomotion import WalkRun, criteria_failures
from topo.plot.animation import draw_pose

__all__ = ["plot_walk"]


def plot_walk(mechanism: Mechanism, run: WalkRun, out: str | os.PathLike, *, min_distance: float | None = None,
              max_drift: float = 5.0) -> None:
    """Write a PNG of ``run`` (recorded with ``poses_per_cycle >= 1``, for the start and end poses)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import colormaps

    tab10 = colormaps["tab10"].colors
    palette = [tab10[k] for k in (2, 4, 1, 9, 5, 6, 8)]  # clear of the links' blue, the points' red, the grey body
    poses = list(run.poses)
    every = np.array([xy for pose in poses for xy in pose.values()] + run.path[:, :2].tolist(), float)
    lo, hi = every.min(axis=0), every.max(axis=0)
    pad = 0.06 * float(np.max(hi - lo))
    width, height = hi - lo + 2 * pad
    fig, ax = plt.subplots(figsize=(6.0, min(10.0, max(3.0, 6.0 * height / width))), dpi=110)
    if poses:
        draw_pose(ax, mechanism, poses[0], kind="kinematic")
        draw_pose(ax, mechanism, poses[-1], kind="kinematic")
        for row, label in ((0, "start"), (-1, f"after {run.cycles} cycles")):
            x, y = run.path[row, :2]
            ax.annotate(label, (x, y), xytext=(6, -12), textcoords="offset points", fontsize=8, zorder=10)
    for i, foot in enumerate(run.feet):
        prints = np.array([(x, y) for f, _, x, y in run.touchdowns if f == foot], float).reshape(-1, 2)
        ax.scatter(prints[:, 0], prints[:, 1], s=16, marker="s", color=palette[i % len(palette)],
                   zorder=7, label=f"{foot} footprints")
    ax.plot(run.path[:, 0], run.path[:, 1], color="black", linewidth=1.6, zorder=8, label="path of the body")
    rows = run.boundaries()
    ax.scatter(run.path[rows, 0], run.path[rows, 1], s=22, color="black", zorder=9)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.grid(True, linewidth=0.3, alpha=0.5)
    ax.tick_params(labelsize=7)
    ax.set_xlabel(run.units, fontsize=8)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    verdict = "FAILED" if criteria_failures(run, min_distance, max_drift) else "passed"
    ax.set_title(f"{run.mechanism}: gait {run.gait}, {run.cycles} cycles on the floor (pymunk)\n"
                 f"{run.distance_per_cycle:.3g} {run.units} forward and {run.drift_per_cycle:+.2g} deg per cycle, "
                 f"slip {run.slip_per_cycle:.2g} {run.units} per cycle: {verdict}", fontsize=9)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)
