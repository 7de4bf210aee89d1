"""Build the topo sketch for an Arduino UNO (ATmega328P, 16 MHz).

::

    python -m hardware.firmware build [--out DIR] [--core DIR]

Writes ``topo_servo.elf`` and ``topo_servo.hex`` (and the simavr harness
when libsimavr is installed) to DIR, default ``hardware/firmware/build``,
and prints flash and RAM use. Exit status 0, or 2 with the compiler's message.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .build import DEFAULT_OUT, BuildError, build


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hardware.firmware", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    make = commands.add_parser("build", help="compile the sketch for an UNO")
    make.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory (default %(default)s)")
    make.add_argument("--core", type=Path, default=None,
                      help="the Arduino AVR core (default /usr/share/arduino/hardware/arduino/avr)")
    args = parser.parse_args(argv)
    try:
        result = build(args.out, core=args.core)
    except BuildError as exc:
        print(f"hardware.firmware: error: {exc}", file=sys.stderr)
        return 2
    print(result.report())
    return 0


if __name__ == "__main__":
    sys.exit(main())
