"""The ``fake`` backend: a servo board in memory, for users without hardware.

It takes the same calibrations, refuses the same limits and pulses as the
real path (the checks live in :class:`hardware.base.Backend` and
:func:`hardware.calibration.avr_limit_problems`, shared with the serial
backends), and models what a hobby servo does with a pulse: it turns toward
the commanded angle at most ``slew_deg_per_s`` degrees per second. Time comes
from a :class:`hardware.clock.Clock`, so a test can step through a gait.

What a fake servo cannot know, it does not invent: before its first pulse a
servo's angle is unknown (None); the first pulse is taken as where it is.

Examples
--------
>>> from hardware.clock import ManualClock
>>> from topo.model import ServoCalibration
>>> clock = ManualClock()
>>> fake = FakeBackend(clock=clock).open()
>>> fake.attach([ServoCalibration("R1", channel=0, pin=3, slew_deg_per_s=300)])
>>> fake.angles()
{0: None}
>>> fake.move({0: 544})          # 0 degrees
>>> fake.move({0: 2400})         # ask for 180 degrees...
>>> clock.sleep(0.2); fake.angles()   # ...60 degrees later
{0: 60.0}
>>> clock.sleep(1.0); fake.angles()
{0: 180.0}
"""

from __future__ import annotations

from dataclasses import dataclass

from topo.errors import HardwareError
from topo.model import ServoCalibration

from .base import Backend
from .calibration import degrees_of_pulse
from .clock import Clock, SystemClock

__all__ = ["FakeBackend", "FAKE_CHANNELS"]

#: Channels of the fake board: as many as the AVR Servo library drives on an UNO.
FAKE_CHANNELS = 12


@dataclass(slots=True)
class _Servo:
    calibration: ServoCalibration
    since: float = 0.0            # time of the last command
    start: float | None = None    # angle at that time (None: never pulsed)
    target: float | None = None   # commanded angle

    def angle(self, now: float) -> float | None:
        if self.start is None or self.target is None:
            return None
        reach = self.calibration.slew_deg_per_s * max(0.0, now - self.since)
        step = max(-reach, min(reach, self.target - self.start))
        return self.start + step


class FakeBackend(Backend):
    """A servo board in memory that models slew; see the module docstring.

    Parameters
    ----------
    clock : Clock, optional
        Source of time for the slew model (default: the system clock).
    channels : int
        Number of channels of the fake board (default 12).

    Attributes
    ----------
    log : list of (float, dict)
        Every pose received: the clock time and ``{channel: us}``.
    """

    name = "fake"
    option_names = ("clock", "channels")

    def __init__(self, port: str | None = None, *, clock: Clock | None = None,
                 channels: int = FAKE_CHANNELS):
        super().__init__(port)
        self.clock = clock if clock is not None else SystemClock()
        self.channels = channels
        self.log: list[tuple[float, dict[int, int]]] = []
        self._servos: dict[int, _Servo] = {}

    def _open(self) -> str:
        return f"fake topo-servo board ({self.channels} channels)"

    def _attach(self, calibrations: tuple[ServoCalibration, ...]) -> None:
        for calib in calibrations:
            if not 0 <= calib.channel < self.channels:
                raise HardwareError(f"fake board has channels 0..{self.channels - 1}, "
                                    f"not {calib.channel} ({calib.actuator})")
        for calib in calibrations:
            self._servos[calib.channel] = _Servo(calib)

    def _move(self, pulses: dict[int, int]) -> None:
        now = self.clock.now()
        self.log.append((now, dict(pulses)))
        for ch, us in pulses.items():
            servo = self._servos[ch]
            here = servo.angle(now)
            servo.target = degrees_of_pulse(servo.calibration, us)
            servo.start = servo.target if here is None else here
            servo.since = now

    def _stop(self) -> None:
        self._servos.clear()

    def _close(self) -> None:
        self._servos.clear()

    def angles(self) -> dict[int, float | None]:
        """The modelled servo angle (degrees) of every attached channel, now."""
        now = self.clock.now()
        return {ch: servo.angle(now) for ch, servo in sorted(self._servos.items())}

    def lag(self) -> dict[int, float]:
        """How far (degrees) each pulsed servo still is from its commanded angle."""
        now = self.clock.now()
        angles = {ch: (s.target, s.angle(now)) for ch, s in sorted(self._servos.items())}
        return {ch: abs(target - angle) for ch, (target, angle) in angles.items()
                if target is not None and angle is not None}
