"""Drive a mechanism's servos: backends, calibration and the gait player.

A mechanism file with a ``hardware`` section says which servo moves each
actuator (channel, pin, pulse limits, offset, direction). This package turns
actuator values into pulse widths and sends them to a board:

``fake``
    a board in memory that models servo slew (no hardware needed);
``arduino``
    an Arduino running the topo sketch (``hardware/firmware/topo_servo``)
    over the ``topo-servo`` serial protocol: checksums, resends, a watchdog,
    an emergency stop;
``firmata``
    an Arduino running the stock StandardFirmata (no watchdog, checksum or
    emergency stop: prefer the topo sketch for a robot that can hurt itself).

The API (what ``topo drive`` and a GUI use)::

    backend = hardware.open_backend(name_or_url, port=None, **options)
    backend.open()                     # done by open_backend unless do_not_open=True
    backend.attach(calibrations)       # ServoCalibration per actuator
    backend.move({channel: us, ...})   # one pose
    backend.stop()                     # detach every channel (servos go limp)
    backend.close()
    backend.state                      # {"connected", "device", "last_error", ...}

A backend is a context manager: leaving the block stops and closes it, on
errors and Ctrl-C too. Options: ``clock`` and ``channels`` (fake);
``timeout`` (reply, default 0.5 s), ``connect_timeout`` (handshake, default
5 s), ``baudrate`` and, for ``arduino``, ``watchdog_ms`` (default 500).
Errors are :class:`topo.errors.UsageError` (status 2: refused on the host,
nothing sent) and :class:`topo.errors.HardwareError` (status 4: port,
handshake, device refusal or silence).

Gaits are planned and checked whole before anything is sent
(:func:`hardware.player.plan_gait`), then played
(:func:`hardware.player.play`).

Examples
--------
>>> import hardware
>>> from topo import load
>>> lizard = load("lizard")
>>> with hardware.open_backend("fake") as board:
...     board.attach(lizard.hardware)
...     board.move({0: 1683, 1: 1266, 2: 1266, 3: 1266})
...     board.state["device"]
'fake topo-servo board (12 channels)'
"""

from __future__ import annotations

from .base import (
    ENTRY_POINT_GROUP,
    Backend,
    backend_class,
    backend_names,
    open_backend,
    register_backend,
    split_url,
    unregister_backend,
)

__all__ = ["Backend", "open_backend", "backend_class", "backend_names", "register_backend", "unregister_backend",
           "split_url", "ENTRY_POINT_GROUP"]
