"""Speed of the pymunk physics check on the robotic lizard.

Times, for each driver (kinematic, servo):

- bare ``pymunk.Space.step`` calls on the lizard's space (13 bodies, 16
  pivots), the simulation's ceiling;
- :meth:`topo.physics.simulation.Simulation.step` with the actuators steered toward a
  moving target each step (what a played gait costs without reading back);
- the ``walk`` gait played through :func:`topo.physics.check.play_gait`,
  which also reads every joint and point each step and compares with the
  kinematic solution: its steps per second and how much faster than real
  time it runs (simulated seconds per wall-clock second);
- the whole pose check (:func:`topo.physics.check.check`, 8 poses);
- the gait's steps with the read-back as before (every body read one
  attribute at a time after each step, probes transformed each step), the
  general loop of :meth:`Simulation.drive` (pymunk's wrappers, one
  ``pymunk.batch`` read per step) and :meth:`Simulation.drive` now (the
  direct loop of :mod:`topo.physics.fastpath`: the driven bodies' settings
  computed for the whole path, Chipmunk called directly): steps per second
  of each, on the same inputs, with the goal of 30 k steps/s (bare steps:
  the ceiling).

Times are processor time (``time.process_time``), the best of ``--runs``:
the machine may be shared.

Each figure is the best of ``--runs`` runs. Usage:
``python benchmarks/bench_physics.py [--runs R] [--steps N] [--dt S]``
"""

from __future__ import annotations

import argparse
import math
import time


def best(runs: int, work) -> float:
    """Smallest processor time of ``runs`` calls of ``work()``."""
    times = []
    for _ in range(runs):
        start = time.process_time()
        work()
        times.append(time.process_time() - start)
    return min(times)


def drive_reading_each_body(sim, inputs) -> None:
    """Step along ``inputs`` reading the bodies back as the simulation did before batched reads."""
    import numpy as np

    names = list(inputs)
    columns = np.column_stack([np.asarray(inputs[a], float) for a in names])
    bodies = sim._body_list
    index, local = sim._readout.body, sim._readout.local
    out = np.empty((len(columns), len(sim.probes), 2))
    for i in range(len(columns)):
        sim.step(dict(zip(names, columns[i].tolist(), strict=True)))
        poses = np.array([(b.position.x, b.position.y, b.angle) for b in bodies], float)
        pose = poses[index]
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        out[i] = np.column_stack((pose[:, 0] + c * local[:, 0] - s * local[:, 1],
                                  pose[:, 1] + s * local[:, 0] + c * local[:, 1]))


def general_loop(sim, inputs) -> None:
    """:meth:`Simulation.drive` with its direct loop turned off (pymunk's wrappers every step)."""
    from topo.physics import motion

    direct = motion.drive_kinematic
    motion.drive_kinematic = lambda *args: None
    try:
        sim.drive(inputs)
    finally:
        motion.drive_kinematic = direct


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--steps", type=int, default=4800, help="steps per stepping run (default 4800)")
    parser.add_argument("--dt", type=float, default=1.0 / 240.0, help="time step in seconds (default 1/240)")
    args = parser.parse_args()

    import numpy as np
    import pymunk

    from topo.analysis import assembly_plan
    from topo.loader import load
    from topo.physics.check import check, gait_solution, play_gait
    from topo.physics.simulation import Simulation

    lizard = load("lizard")
    plan = assembly_plan(lizard)
    print(f"pymunk {pymunk.version} (Chipmunk {pymunk.chipmunk_version}); lizard: "
          f"{len(lizard.links)} links, {len(lizard.joints)} pairs; dt = {args.dt * 1e3:.3g} ms; "
          f"best of {args.runs}")
    print(f"{'driver':<10} {'bare step/s':>12} {'steer step/s':>13} {'gait step/s':>12} "
          f"{'x real time':>12} {'check 8 poses':>14} {'reads before':>13} {'general':>9} {'reads now':>10}")
    _, walk, _ = gait_solution(lizard, plan, "walk", np.arange(1, args.steps + 1) * args.dt)
    for driver in ("kinematic", "servo"):
        sim = Simulation(lizard, plan, driver=driver, dt=args.dt)

        def bare(sim=sim):
            for _ in range(args.steps):
                sim.space.step(sim.dt)

        def steer(sim=sim):
            for k in range(args.steps):
                swing = 15.0 * math.sin(2 * math.pi * k * sim.dt / 2.0)
                sim.step({"R1": 110.0 + swing, "R5": 70.0 + swing, "R11": 70.0 - swing, "R12": 110.0 - swing})

        bare_rate = args.steps / best(args.runs, bare)
        steer_rate = args.steps / best(args.runs, steer)
        gait = max((play_gait(lizard, "walk", driver=driver, plan=plan, dt=args.dt) for _ in range(args.runs)),
                   key=lambda run: run.steps_per_second)
        whole = best(args.runs, lambda driver=driver: check(lizard, driver=driver, plan=plan, dt=args.dt))
        before = args.steps / best(args.runs, lambda sim=sim: drive_reading_each_body(sim, walk))
        general = args.steps / best(args.runs, lambda sim=sim: general_loop(sim, walk))
        now = args.steps / best(args.runs, lambda sim=sim: sim.drive(walk))
        print(f"{driver:<10} {bare_rate:>12.0f} {steer_rate:>13.0f} {gait.steps_per_second:>12.0f} "
              f"{gait.real_time_factor:>11.1f}x {whole:>12.3f} s {before:>13.0f} {general:>9.0f} {now:>10.0f}")
    print("goal: the kinematic gait (reads now) at least 30000 steps/s")


if __name__ == "__main__":
    main()
