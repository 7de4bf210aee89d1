"""Key frames of the bundled quadruped's trot, by inverse kinematics with topo's own solver.

Each foot follows an elliptic path in its hip's frame: the lower half of an
ellipse (nearly flat, ``DEPTH`` deep) in stance, from front to back, and the
upper half (``LIFT`` high) in swing, back to front; front-left and rear-right
in phase, the other diagonal half a cycle later (a trot). The hip angles
that put the foot on its path are found by Gauss-Newton over
``assembly_plan(five-bar-leg).solve`` (the Jacobian by central differences,
all samples in one vectorized solve). Run it to print the ``gaits:`` section
of ``mechanisms/quadruped.yaml``::

    python benchmarks/quadruped_trot.py
"""

from __future__ import annotations

import math

import numpy as np

from topo.analysis import assembly_plan
from topo.loader import load

CENTRE = (0.0, -25.0)   # cm, below the hip
STRIDE = 5.0            # half the stroke along x
LIFT = 4.0              # swing height
DEPTH = 0.5             # stance sag
FRAMES = 16
PERIOD = 1.2
LEGS = {"fl": 0.0, "fr": 0.5, "rl": 0.5, "rr": 0.0}   # phase of each leg in the cycle
#: Each leg's two motors in the quadruped (left and right legs share the hip pin, fl.hip or rl.hip).
MOTORS = {"fl": ("fl.hip", "fl.hip#2"), "fr": ("fl.hip#3", "fl.hip#4"),
          "rl": ("rl.hip", "rl.hip#2"), "rr": ("rl.hip#3", "rl.hip#4")}


def foot_path(s: np.ndarray) -> np.ndarray:
    """Foot position in the hip frame at cycle fraction ``s`` (stance for s < 1/2), shape (..., 2)."""
    s = np.mod(s, 1.0)
    stance = s < 0.5
    u = np.where(stance, 2.0 * s, 2.0 * s - 1.0) * math.pi
    x = np.where(stance, STRIDE * np.cos(u), -STRIDE * np.cos(u))
    y = CENTRE[1] + np.where(stance, -DEPTH * np.sin(u), LIFT * np.sin(u))
    return np.stack([CENTRE[0] + x, y], axis=-1)


def hip_angles(targets: np.ndarray, iterations: int = 30, step: float = 1e-4) -> np.ndarray:
    """Actuator values (hip, hip#2) putting the leg's foot at each target, shape (N, 2); Gauss-Newton."""
    leg = load("five-bar-leg")
    plan = assembly_plan(leg)
    q = np.tile([plan.reference_inputs["hip"], plan.reference_inputs["hip#2"]], (len(targets), 1))
    for _ in range(iterations):
        probe = np.concatenate([q, q + [step, 0], q - [step, 0], q + [0, step], q - [0, step]])
        sol = plan.solve({"hip": probe[:, 0], "hip#2": probe[:, 1]})
        if not np.all(sol.reachable):
            raise RuntimeError("a foot target the leg cannot reach")
        foot = np.asarray(sol.points["foot"]).reshape(5, len(targets), 2)
        jac = np.stack([(foot[1] - foot[2]) / (2 * step), (foot[3] - foot[4]) / (2 * step)], axis=-1)
        q = q - np.linalg.solve(jac, (foot[0] - targets)[..., None])[..., 0]
    return q


def trot() -> list[dict[str, float]]:
    """The key frames: every leg's two hip angles, rounded to 1e-6 degree."""
    s = np.arange(FRAMES) / FRAMES
    frames = [dict() for _ in range(FRAMES)]
    for leg, phase in LEGS.items():
        q = hip_angles(foot_path(s + phase))
        for i in range(FRAMES):
            front, rear = MOTORS[leg]
            frames[i][front] = round(float(q[i, 0]), 6)
            frames[i][rear] = round(float(q[i, 1]), 6)
    return frames


def main() -> None:
    print("gaits:")
    print(f"  trot:                # by benchmarks/quadruped_trot.py: elliptic foot paths, {FRAMES} frames")
    print(f"    period: {PERIOD}")
    print("    frames:")
    for frame in trot():
        print("      - {" + ", ".join(f"{k}: {v:.6f}" for k, v in frame.items()) + "}")
    print("    contacts:")
    for i in range(FRAMES):
        first = (i / FRAMES) < 0.5
        print("      - " + ("[fl.foot, rr.foot]" if first else "[fr.foot, rl.foot]"))


if __name__ == "__main__":
    main()
