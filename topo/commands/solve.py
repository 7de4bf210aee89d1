"""Solve the positions of a mechanism for given actuator values.

``topo solve FILE --set J=VALUE ...`` prints every joint and point; an
actuator not set keeps its reference value, and the output says so. A pose
that cannot be assembled exits with status 3, naming the loop at fault and
how far it is from closing.
"""

from __future__ import annotations

from topo.commands import Output, add_mechanism_argument, to_json


def configure(parser) -> None:
    add_mechanism_argument(parser)
    parser.add_argument("--set", dest="settings", action="append", default=[], metavar="J=VALUE",
                        help="an actuator value (degrees for R, length units for P); repeatable")
    parser.add_argument("--solver", default="auto",
                        help="'auto' (analytic before numeric, per loop) or a solver name, e.g. 'newton'")
    parser.add_argument("--json", action="store_true", help="print the solution object as JSON")


def plan_for(mechanism, solver: str):
    """The assembly plan with ``solver``, an unknown solver name being a usage error."""
    import solvers
    from topo.errors import UsageError
    from topo.kinematics.assembly import assembly_plan

    if solver != "auto" and solver not in solvers.available():
        raise UsageError(f"--solver {solver!r}: no such solver; available: auto, {', '.join(solvers.available())}")
    return assembly_plan(mechanism, solver)


def run(args) -> Output:
    from topo.kinematics.actuation import parse_settings, wrap
    from topo.kinematics.assembly import format_pose
    from topo.loader import load

    mechanism = load(args.file)
    values = parse_settings(args.settings)
    plan = plan_for(mechanism, args.solver)
    plan.check(values)
    solution = plan.solve(values)
    error = plan.failure(solution, 0)
    if error is not None:
        raise error
    pose = solution.pose(0)
    for drive in plan.drives:  # a full-turn value is taken modulo 360 and reported in its window
        if drive.full_turn and drive.name in pose["inputs"]:
            pose["inputs"][drive.name] = wrap(pose["inputs"][drive.name], drive.window)
    if args.json:
        return Output(to_json(pose))
    defaulted = tuple(n for n in plan.actuators if n not in values)
    lines = [f"{mechanism.name}: solved pose"]
    if plan.source == "auto":
        lines.append(f"  actuators chosen by topo (the file declares none): {', '.join(plan.actuators)}")
    lines += format_pose(pose, mechanism.units, defaulted=defaulted)
    if defaulted:
        lines.append(f"  not set, kept at the reference value: {', '.join(defaulted)}")
    return Output("\n".join(lines))
