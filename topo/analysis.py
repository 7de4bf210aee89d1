"""The analysis report of ``topo analyze``.

:func:`analyze` runs every analysis on a mechanism and returns one JSON-ready
dictionary (keys: the CLI contract, section 3); :func:`format_report` renders
it for people. The steps follow Yang's procedure: topology and loops, DOF by
several methods, POC sets and ξ, inactive pairs, driving pairs, then the
solved reference pose.

Examples
--------
>>> from topo.loader import load
>>> report = analyze(load("five-bar"))
>>> report["counts"], report["dof"]["grubler"]
({'links': 5, 'joints': 5, 'loops': 1}, 2)
"""

from __future__ import annotations

import textwrap
from typing import Any

from topo.loops import find_loops
from topo.model import Mechanism
from topo.structure.dof import grubler

__all__ = ["analyze", "format_report"]


def analyze(mechanism: Mechanism) -> dict[str, Any]:
    """Analyze ``mechanism`` and return the report dictionary."""
    loops = find_loops(mechanism)
    report: dict[str, Any] = {
        "name": mechanism.name,
        "description": mechanism.description,
        "file": mechanism.source,
        "units": mechanism.units,
        "counts": {"links": len(mechanism.links), "joints": len(mechanism.joints), "loops": len(loops)},
        "loops": [
            {"id": loop.id, "links": list(loop.links), "joints": list(loop.joints), "kind": loop.kind}
            for loop in loops
        ],
        "dof": {"grubler": grubler(mechanism)},
        "warnings": [],
    }
    from topo.structure.dof import mobility_report  # POC sets, ξ, numeric mobility, driving pairs, κ

    mobility = mobility_report(mechanism, loops)
    for entry, extra in zip(report["loops"], mobility["loops"]):
        entry.update(extra)
    report["dof"].update(mobility["dof"])
    for key in ("poc", "driving", "inactive", "kappa"):
        report[key] = mobility[key]
    report["warnings"] += mobility["warnings"]
    from topo.kinematics.assembly import reference_solution  # the solved reference pose (spec section 3)

    report["solution"], pose_warnings = reference_solution(mechanism)
    report["warnings"] += pose_warnings
    return report


def format_report(report: dict[str, Any]) -> str:
    """Render an analysis report as text."""
    counts = report["counts"]
    lines = [f"{report['name']}", f"  file: {report['file']}"]
    if report.get("description"):
        lines += textwrap.wrap(report["description"], 88, initial_indent="  ", subsequent_indent="  ")
    lines += [
        "",
        "Topology",
        f"  links n = {counts['links']}, joints (pairs) j = {counts['joints']}, "
        f"independent loops v = j - n + 1 = {counts['loops']}",
    ]
    loops = report["loops"]
    width = {key: max((len(" ".join(loop[key])) for loop in loops), default=0) for key in ("joints", "links")}
    for loop in loops:
        xi = f"   ξ = {loop['xi']}" if "xi" in loop else ""
        lines.append(f"  {loop['id']:<4}{loop['kind']:<11}joints {' '.join(loop['joints']):<{width['joints']}}"
                     f"   links {' '.join(loop['links']):<{width['links']}}{xi}".rstrip())
    dof = report["dof"]
    lines += ["", "Degrees of freedom", f"  Grübler-Kutzbach 3(n - 1) - 2j = {dof['grubler']}"]
    for key, label in (("poc", "Yang POC  F = Σf - Σξ"), ("numeric", "Jacobian rank  j - rank")):
        if key in dof:
            lines.append(f"  {label} = {dof[key]}")
    from topo.structure.dof import format_procedure

    procedure = format_procedure(report)
    if procedure:
        lines += [""] + procedure
    if "solution" in report:
        from topo.kinematics.assembly import format_pose

        lines += ["", "Reference pose"] + format_pose(report["solution"], report.get("units", ""))
    if report["warnings"]:
        lines += ["", "Warnings"] + [f"  - {w}" for w in report["warnings"]]
    return "\n".join(lines)
