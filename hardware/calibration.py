"""Servo calibration: which servo drives each actuator, and what a board can store.

Each actuator of a mechanism with a ``hardware`` section drives one hobby
servo through a :class:`topo.model.ServoCalibration`. For an actuator value
``v`` (mechanism-format.md, "Hardware")::

    servo_deg = offset + direction * v
    pulse_us  = floor(min_us + (max_us - min_us) * (servo_deg - min_deg) / (max_deg - min_deg) + 0.5)

in float64 on the host: :meth:`ServoCalibration.pulses` is the one place
this formula is written (arrays and single values alike), and
:mod:`hardware.commands` the one path that turns values into commands.

The AVR ``Servo`` library (used by the topo sketch and by StandardFirmata)
stores the limits given to ``attach(pin, min, max)`` as ``int8_t`` offsets in
steps of 4 µs: ``(MIN_PULSE_WIDTH - min) / 4`` and ``(MAX_PULSE_WIDTH - max) /
4`` with ``MIN_PULSE_WIDTH = 544`` and ``MAX_PULSE_WIDTH = 2400``. A limit it
cannot store exactly is silently changed (truncated, or wrapped round the
int8 range), so :func:`avr_limit_problems` refuses those before anything is
sent: ``min_us`` must be one of 36, 40, ..., 1056 and ``max_us`` one of 1892,
1896, ..., 2912.

Examples
--------
>>> from topo.model import ServoCalibration
>>> r12 = ServoCalibration("R12", channel=3, pin=9, direction=-1, offset=180)
>>> r12.pulses([110, 90, 130]).tolist()
[1266, 1472, 1060]
>>> avr_limit_problems(ServoCalibration("R1", 0, 3, min_us=550))
['min_us 550 cannot be stored by the AVR Servo library (steps of 4 us from 544, within 36..1056); use 548 or 552']
"""

from __future__ import annotations

from collections.abc import Sequence

from topo.errors import MechanismFileError, Problem
from topo.model import Mechanism, ServoCalibration

__all__ = [
    "AVR_MIN_PULSE_WIDTH",
    "AVR_MAX_PULSE_WIDTH",
    "degrees_of_pulse",
    "avr_stored_limit",
    "avr_limit_problems",
    "calibrations_for",
]

#: The AVR Servo library's reference limits (Servo.h), in microseconds.
AVR_MIN_PULSE_WIDTH = 544
AVR_MAX_PULSE_WIDTH = 2400


def degrees_of_pulse(calibration: ServoCalibration, us: float) -> float:
    """Servo angle (degrees) that a pulse width commands (the inverse map, unrounded).

    >>> from topo.model import ServoCalibration
    >>> degrees_of_pulse(ServoCalibration("R1", 0, 3), 1472)
    90.0
    """
    c = calibration
    return float(c.min_deg + (us - c.min_us) * (c.max_deg - c.min_deg) / (c.max_us - c.min_us))


def avr_stored_limit(us: int, reference: int) -> int | None:
    """The limit ``Servo::attach`` really keeps for ``us``, or None if it wraps.

    Mirrors ``int8_t stored = (reference - us) / 4`` (C division truncates
    toward zero) and ``reference - stored * 4``.

    >>> avr_stored_limit(500, 544), avr_stored_limit(546, 544), avr_stored_limit(32, 544)
    (500, 544, None)
    """
    diff = reference - int(us)
    stored = abs(diff) // 4 * (1 if diff >= 0 else -1)
    if not -128 <= stored <= 127:
        return None
    return reference - stored * 4


def avr_limit_problems(calibration: ServoCalibration, lowest_min: int | None = None,
                       reason: str = "") -> list[str]:
    """Why the AVR Servo library cannot hold this calibration's limits (empty: it can).

    Parameters
    ----------
    calibration : ServoCalibration
    lowest_min : int, optional
        A further lower bound on ``min_us`` that the firmware imposes
        (StandardFirmata: 544), and the ``reason`` to give for it.
    """
    problems = []
    for key, us, ref in (("min_us", calibration.min_us, AVR_MIN_PULSE_WIDTH),
                         ("max_us", calibration.max_us, AVR_MAX_PULSE_WIDTH)):
        lo, hi = ref - 127 * 4, ref + 128 * 4
        if avr_stored_limit(us, ref) != us:
            k = (us - ref) // 4
            nearest = {ref + 4 * k, ref + 4 * (k + 1)} if (us - ref) % 4 else {us}
            hint = " or ".join(str(v) for v in sorted({max(lo, min(hi, v)) for v in nearest}))
            problems.append(f"{key} {us} cannot be stored by the AVR Servo library (steps of 4 us "
                            f"from {ref}, within {lo}..{hi}); use {hint}")
    if lowest_min is not None and calibration.min_us < lowest_min:
        because = f" ({reason})" if reason else ""
        problems.append(f"min_us {calibration.min_us} is below {lowest_min}{because}")
    return problems


def calibrations_for(mechanism: Mechanism, actuators: Sequence[str]) -> tuple[ServoCalibration, ...]:
    """The calibrations of ``actuators``, in that order.

    Raises
    ------
    MechanismFileError
        Naming every actuator without a ``hardware`` entry (status 2).
    """
    found, problems = [], []
    for name in actuators:
        calib = mechanism.hardware_for(name)
        if calib is None:
            where = "hardware" if mechanism.hardware else ""
            line, col = mechanism.location(where) if where else mechanism.location(f"actuators.{name}")
            what = "has no entry in the hardware section" if mechanism.hardware else \
                "cannot be driven: the file has no hardware section"
            problems.append(Problem(mechanism.source, line, col,
                                    f"actuator {name!r} {what} (channel, pin and pulse limits of its servo)"))
        else:
            found.append(calib)
    if problems:
        raise MechanismFileError(problems)
    return tuple(found)
