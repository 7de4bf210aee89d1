"""Build the topo sketch for an Arduino UNO with the system's AVR toolchain.

The sketch needs nothing beyond the Arduino AVR core (it generates its servo
pulses itself), so Debian's archive is enough: ``gcc-avr``, ``avr-libc`` and
``arduino-core-avr``. :func:`build` compiles the sketch and the few core
files it uses with ``avr-g++``/``avr-gcc`` for an ATmega328P at 16 MHz (as
the Arduino IDE does, without its builder), writes ``topo_servo.elf`` and
``topo_servo.hex`` and measures flash and RAM with ``avr-size``. With
libsimavr installed (``simavr``, ``libsimavr-dev``) it also builds the
simulator harness (:mod:`hardware.emulators.avr`) with ``gcc``.

Examples
--------
>>> from hardware.firmware.build import Sizes
>>> Sizes(text=7000, data=500, bss=600).flash, Sizes(text=7000, data=500, bss=600).ram
(7500, 1100)
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

__all__ = ["BuildError", "Build", "Sizes", "build", "build_harness", "find_core", "up_to_date",
           "SKETCH", "HARNESS_SOURCE", "DEFAULT_OUT", "FLASH_BYTES", "RAM_BYTES", "RAM_START"]

SKETCH = Path(__file__).parent / "topo_servo" / "topo_servo.ino"
HARNESS_SOURCE = Path(__file__).parents[1] / "emulators" / "avr" / "harness.c"
#: Where ``build`` writes without ``--out`` (not part of the repository).
DEFAULT_OUT = Path(__file__).parent / "build"
#: Where distributions install the Arduino AVR core (Debian: arduino-core-avr).
CORE_CANDIDATES = (Path("/usr/share/arduino/hardware/arduino/avr"),)
MCU = "atmega328p"
F_CPU = 16_000_000
#: An UNO's flash without its 512-byte bootloader, and its SRAM (from address 0x100).
FLASH_BYTES = 32256
RAM_BYTES = 2048
RAM_START = 0x100
#: The core files the sketch links against (serial port, millis, pins, main).
CORE_SOURCES = ("wiring.c", "wiring_digital.c", "hooks.c", "main.cpp", "abi.cpp", "new.cpp",
                "HardwareSerial.cpp", "HardwareSerial0.cpp", "Print.cpp")
_COMMON = ["-Os", "-g", f"-mmcu={MCU}", f"-DF_CPU={F_CPU}L", "-DARDUINO=10813", "-DARDUINO_AVR_UNO",
           "-DARDUINO_ARCH_AVR", "-ffunction-sections", "-fdata-sections"]
_CXX = ["-std=gnu++11", "-fno-exceptions", "-fno-threadsafe-statics", "-fpermissive"]


class BuildError(Exception):
    """A tool is missing or a compiler refused; the message has its output."""


@dataclass(frozen=True)
class Sizes:
    """Section sizes of the ELF in bytes (``avr-size -A``)."""

    text: int
    data: int
    bss: int

    @property
    def flash(self) -> int:
        """Bytes of flash: the code and the initial values of the data."""
        return self.text + self.data

    @property
    def ram(self) -> int:
        """Bytes of static RAM; the stack grows down toward them from the top."""
        return self.data + self.bss


@dataclass(frozen=True)
class Build:
    """What :func:`build` wrote."""

    elf: Path
    hex: Path
    sizes: Sizes
    harness: Path | None

    def report(self) -> str:
        """The lines ``python -m hardware.firmware build`` prints."""
        s = self.sizes
        lines = [f"{self.elf.name}, {self.hex.name} in {self.elf.parent}",
                 f"flash: {s.flash} of {FLASH_BYTES} bytes ({100 * s.flash / FLASH_BYTES:.1f} %)",
                 f"RAM: {s.ram} of {RAM_BYTES} bytes ({100 * s.ram / RAM_BYTES:.1f} %), "
                 f"{RAM_BYTES - s.ram} left for the stack"]
        lines.append(f"simavr harness: {self.harness}" if self.harness else
                     "simavr harness: not built (no libsimavr: install simavr and libsimavr-dev)")
        return "\n".join(lines)


def find_core(core: Path | None = None) -> Path:
    """The Arduino AVR core directory (``cores/arduino``, ``variants/standard``)."""
    for candidate in ([core] if core else CORE_CANDIDATES):
        if (candidate / "cores" / "arduino" / "Arduino.h").is_file():
            return candidate
    where = core or " or ".join(map(str, CORE_CANDIDATES))
    raise BuildError(f"no Arduino AVR core in {where} (Debian: apt install arduino-core-avr)")


def _tool(name: str, package: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise BuildError(f"{name} not found (Debian: apt install {package})")
    return path


def _run(command: list[str], what: str) -> str:
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise BuildError(f"{what} failed:\n{done.stdout}{done.stderr}".rstrip())
    return done.stdout


def sizes_of(elf: Path) -> Sizes:
    """Section sizes of an AVR ELF, from ``avr-size -A``."""
    out = _run([_tool("avr-size", "binutils-avr"), "-A", str(elf)], "avr-size")
    found = {}
    for line in out.splitlines():
        fields = line.split()
        if len(fields) >= 2 and fields[0].startswith(".") and fields[1].isdigit():
            found[fields[0]] = int(fields[1])
    return Sizes(text=found.get(".text", 0), data=found.get(".data", 0),
                 bss=found.get(".bss", 0) + found.get(".noinit", 0))


def build(out: Path = DEFAULT_OUT, *, core: Path | None = None, harness: bool = True) -> Build:
    """Compile the sketch (and the harness when libsimavr is there) into ``out``.

    Raises
    ------
    BuildError
        A tool or the core is missing, or a compiler refused (its output in the message).
    """
    gcc, gxx = _tool("avr-gcc", "gcc-avr avr-libc"), _tool("avr-g++", "gcc-avr avr-libc")
    objcopy = _tool("avr-objcopy", "binutils-avr")
    root = find_core(core)
    out = Path(out)
    objects = out / "obj"
    objects.mkdir(parents=True, exist_ok=True)
    include = [f"-I{root / 'cores' / 'arduino'}", f"-I{root / 'variants' / 'standard'}"]

    # What the Arduino builder does to a sketch: include Arduino.h first. The
    # sketch defines every function before its use, so it needs no prototypes.
    source = objects / "topo_servo.ino.cpp"
    source.write_text(f'#include <Arduino.h>\n#line 1 "{SKETCH}"\n{SKETCH.read_text()}')
    compiled = [objects / "topo_servo.ino.o"]
    _run([gxx, *_COMMON, *_CXX, *include, "-Wall", "-Wextra", "-c", str(source), "-o", str(compiled[0])],
         f"avr-g++ on {SKETCH.name}")
    for name in CORE_SOURCES:
        path = root / "cores" / "arduino" / name
        target = objects / f"{name}.o"
        compiler = [gxx, *_CXX] if name.endswith(".cpp") else [gcc, "-std=gnu11"]
        _run([*compiler, *_COMMON, *include, "-w", "-c", str(path), "-o", str(target)], f"compiling the core's {name}")
        compiled.append(target)

    elf, hex_file = out / "topo_servo.elf", out / "topo_servo.hex"
    _run([gcc, "-Os", "-g", f"-mmcu={MCU}", "-Wl,--gc-sections", "-o", str(elf), *map(str, compiled), "-lm"],
         "linking topo_servo.elf")
    _run([objcopy, "-O", "ihex", "-R", ".eeprom", str(elf), str(hex_file)], "avr-objcopy")
    sizes = sizes_of(elf)
    if sizes.flash > FLASH_BYTES or sizes.ram >= RAM_BYTES:
        raise BuildError(f"topo_servo does not fit an UNO: {sizes.flash} bytes of flash, {sizes.ram} of RAM")
    return Build(elf, hex_file, sizes, build_harness(out) if harness else None)


def build_harness(out: Path) -> Path | None:
    """Compile the simavr harness into ``out``; None when libsimavr is not installed."""
    pkg_config = shutil.which("pkg-config")
    if pkg_config is None or shutil.which("gcc") is None:
        return None
    flags = subprocess.run([pkg_config, "--cflags", "--libs", "simavr"], capture_output=True, text=True)
    if flags.returncode != 0:
        return None
    target = Path(out) / "topo_servo_sim"
    _run(["gcc", "-O2", "-Wall", "-Wextra", "-o", str(target), str(HARNESS_SOURCE), *flags.stdout.split()],
         "gcc on the simavr harness")
    return target


def up_to_date(out: Path = DEFAULT_OUT) -> bool:
    """Whether ``out`` holds a firmware and harness newer than their sources."""
    products = [Path(out) / "topo_servo.elf", Path(out) / "topo_servo_sim"]
    if not all(p.is_file() for p in products):
        return False
    oldest = min(p.stat().st_mtime for p in products)
    return all(src.stat().st_mtime <= oldest for src in (SKETCH, HARNESS_SOURCE))
