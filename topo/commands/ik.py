"""Inverse kinematics: the actuator values that put joints or points at targets.

``topo ik FILE --target NAME=X,Y [--target ...] [--start J=V ...]`` runs
damped Gauss-Newton on the point Jacobian from the reference pose (or the
start), in the reference assembly mode (:mod:`topo.kinematics.ik`): as many
target coordinates as actuators, or a least-squares fit when fewer. Targets
that cannot be reached exit with status 3 and the residual.
"""

from __future__ import annotations

from topo.commands import Output, add_mechanism_argument, to_json


def configure(parser) -> None:
    add_mechanism_argument(parser)
    parser.add_argument("--target", dest="targets", action="append", default=[], metavar="NAME=X,Y",
                        help="where a joint or point should be, in file units; repeatable")
    parser.add_argument("--start", dest="start", action="append", default=[], metavar="J=VALUE",
                        help="an actuator value to start from (default: the reference pose); repeatable")
    parser.add_argument("--json", action="store_true", help="print inputs, residual and solution as JSON")


def parse_targets(texts) -> dict[str, tuple[float, float]]:
    """``--target NAME=X,Y`` options as a mapping (a name given twice is refused)."""
    from topo.errors import UsageError
    from topo.kinematics.statics import parse_load

    targets: dict[str, tuple[float, float]] = {}
    for text in texts:
        try:
            name, xy = parse_load(text)
        except UsageError as exc:
            raise UsageError(str(exc).replace("--load", "--target").replace("NAME=FX,FY", "NAME=X,Y")) from None
        if name in targets:
            raise UsageError(f"--target {name} is given twice")
        targets[name] = xy
    if not targets:
        raise UsageError("give at least one --target NAME=X,Y")
    return targets


def run(args) -> Output:
    from topo.analysis import assembly_plan
    from topo.errors import UnreachableError
    from topo.kinematics.actuation import parse_settings
    from topo.kinematics.ik import inverse
    from topo.kinematics.solution import format_pose
    from topo.loader import load

    mechanism = load(args.file)
    targets = parse_targets(args.targets)
    start = parse_settings(args.start, "--start")
    plan = assembly_plan(mechanism)
    plan.check(start)
    found = inverse(plan, targets, start)
    inputs = {k: float(v[0]) for k, v in found.inputs.items()}
    residual = float(found.residual[0])
    if not found.reached[0]:
        settings = ", ".join(f"{k}={v:g}" for k, v in inputs.items())
        raise UnreachableError(f"the targets cannot be reached in the reference assembly mode: the closest pose "
                               f"found ({settings}) leaves them {residual:.6g} {mechanism.units} away "
                               f"(residual)", gap=residual)
    pose = found.solution.pose(0)
    report = {"inputs": inputs, "residual": residual, "solution": pose}
    if args.json:
        return Output(to_json(report))
    lines = [f"{mechanism.name}: inverse kinematics, {found.iterations} iterations, residual {residual:.3g} "
             f"{mechanism.units}",
             "  targets: " + ", ".join(f"{k} ({x:g}, {y:g})" for k, (x, y) in targets.items())]
    lines += format_pose(pose, mechanism.units)
    return Output("\n".join(lines))
