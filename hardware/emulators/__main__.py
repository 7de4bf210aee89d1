"""Serve an emulated board on a pseudo-terminal until Ctrl-C.

::

    python -m hardware.emulators topo-servo        # or: firmata [--board mega]
    topo drive lizard --backend arduino --port /dev/pts/N

Prints the port to open, then one line per pose the board received.

``python -m hardware.emulators avr [--vcd FILE] [--firmware ELF]`` runs the
real firmware in simavr instead (see :mod:`hardware.emulators.avr`; it builds
the firmware and harness first when they are missing or older than their
sources): it prints only the terminal's path, then runs until SIGTERM or
Ctrl-C (exit 0 after closing the trace).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..firmware.build import DEFAULT_OUT, BuildError, build, up_to_date
from .firmata import FirmataEmulator
from .topo_servo import TopoServoEmulator


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hardware.emulators", description=__doc__.splitlines()[0])
    parser.add_argument("kind", metavar="firmware", choices=["topo-servo", "firmata", "avr"])
    parser.add_argument("--board", choices=["uno", "mega"], default="uno", help="for firmata (default uno)")
    parser.add_argument("--no-reset", action="store_true", help="do not reboot when the port is opened")
    parser.add_argument("--vcd", type=Path, help="for avr: write the VCD trace there")
    parser.add_argument("--firmware", type=Path, dest="elf", metavar="ELF",
                        help="for avr: the firmware to run (default: the sketch, built as needed)")
    args = parser.parse_args(argv)
    if args.kind == "avr":
        return _run_avr(args.elf, args.vcd)
    board: TopoServoEmulator | FirmataEmulator
    if args.kind == "topo-servo":
        servo = board = TopoServoEmulator(resets_on_open=not args.no_reset)
        poses: Callable[[], list[Any]] = lambda: servo.moves  # noqa: E731 - both emulators log differently
    else:
        firmata = board = FirmataEmulator(board=args.board, resets_on_open=not args.no_reset)
        poses = lambda: firmata.writes  # noqa: E731
    with board:
        print(f"{args.kind} emulator on {board.port} (Ctrl-C to stop)", flush=True)
        shown = 0
        try:
            while True:
                time.sleep(0.1)
                with board.lock:
                    fresh = poses()[shown:]
                for item in fresh:
                    print(item, flush=True)
                shown += len(fresh)
        except KeyboardInterrupt:
            pass
    return 0


def _run_avr(elf: Path | None, vcd: Path | None) -> int:
    """Exec the simavr harness (it prints the port and handles SIGTERM itself).

    The harness next to ``elf`` (a build directory) runs it; without ``elf``,
    the default build, made or remade first when older than its sources.
    """
    beside = elf.parent / "topo_servo_sim" if elf else None
    if beside is None or not beside.is_file():
        if not up_to_date(DEFAULT_OUT):
            try:
                made = build(DEFAULT_OUT)
            except BuildError as exc:
                print(f"hardware.emulators: error: {exc}", file=sys.stderr)
                return 2
            if made.harness is None:
                print("hardware.emulators: error: the simavr harness needs libsimavr (Debian: apt install "
                      "simavr libsimavr-dev)", file=sys.stderr)
                return 2
        beside = DEFAULT_OUT / "topo_servo_sim"
    firmware = elf or DEFAULT_OUT / "topo_servo.elf"
    if not firmware.is_file():
        print(f"hardware.emulators: error: {firmware}: no such firmware", file=sys.stderr)
        return 2
    command = [str(beside), "--firmware", str(firmware)] + (["--vcd", str(vcd)] if vcd else [])
    sys.stdout.flush()
    os.execv(beside, command)
    return 1   # not reached: execv replaces this process


if __name__ == "__main__":
    sys.exit(main())
