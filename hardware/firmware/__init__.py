"""The topo sketch (``topo_servo/topo_servo.ino``) and its build.

``python -m hardware.firmware build [--out DIR]`` compiles it for an Arduino
UNO with the system's AVR toolchain (see :mod:`.build`) and prints its flash
and RAM use; :mod:`hardware.emulators.avr` runs the result in simavr.
"""
