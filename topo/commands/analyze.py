"""Analyze a mechanism: topology, loops, DOF, POC sets, driving pairs."""

from __future__ import annotations

from topo.commands import Output, add_mechanism_argument, to_json


def configure(parser) -> None:
    add_mechanism_argument(parser)
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args) -> Output:
    from topo.analysis import analyze, format_report
    from topo.loader import load

    report = analyze(load(args.file))
    return Output(to_json(report) if args.json else format_report(report))
