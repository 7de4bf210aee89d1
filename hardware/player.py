"""The gait player: plan every pose, check it all, then send it on time.

A gait (mechanism-format.md, "Gaits") is a cyclic list of key frames of
actuator values; frame ``i`` of ``n`` is at ``t = i * period / n`` and the
values between frames are interpolated linearly in actuator space. Driving
it is two steps, and nothing is sent unless the first succeeds whole:

1. :func:`plan_gait` (or :func:`plan_pose` for one ``--set`` pose) builds a
   :class:`Schedule`: a pose every ``1 / rate`` seconds over ``cycles``
   periods, every key frame included exactly, and the closing return to the
   first frame at ``cycles * period``. Every pose is solved with the
   assembly plan (vectorised, one call) and refused as a whole if any pose
   cannot be assembled (:class:`~topo.errors.UnreachableError`, status 3,
   frame and loop named), if an actuator has no servo, or if a servo would
   have to turn faster than its ``slew_deg_per_s`` (it would lag, and the
   linkage would pass through poses nobody solved; status 2, located at the
   frame).
2. :func:`play` attaches the servos and sends the poses at their times on a
   :class:`~hardware.clock.Clock`. Stopping on exit, errors and Ctrl-C is
   the backend's context manager's job (``with backend: play(...)``).

Before the first pose the servos' positions are unknown: they go to the
first frame at their own speed.

Examples
--------
>>> from topo import load
>>> from hardware.clock import ManualClock
>>> from hardware.fake import FakeBackend
>>> lizard = load("lizard")
>>> walk = plan_gait(lizard, "walk", rate=50)
>>> len(walk), float(walk.times[-1]), walk.command(0)
(101, 2.0, {0: 1441, 1: 864, 2: 1276, 3: 781})
>>> clock = ManualClock()
>>> with FakeBackend(clock=clock) as board:
...     play(walk, board, clock)
101
>>> clock.now()
2.0
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from topo.errors import MechanismFileError, Problem, UnreachableError, UsageError
from topo.kinematics.gaits import frame_times, interpolate, key_values, rates, sample
from topo.model import Gait, Mechanism, ServoCalibration

from .base import Backend
from .calibration import calibrations_for, command_pulses, servo_degrees, value_problems
from .clock import Clock, SystemClock

__all__ = ["Schedule", "plan_gait", "plan_pose", "play", "DEFAULT_RATE_HZ"]

DEFAULT_RATE_HZ = 50.0
#: Times closer than this are one pose (a key frame on the rate grid).
_SAME_TIME_S = 1e-9


@dataclass(frozen=True, slots=True)
class Schedule:
    """Every pose of one drive, solved and checked.

    Attributes
    ----------
    mechanism : str
        Name of the mechanism.
    gait : str or None
        The gait played, None for a single pose.
    calibrations : tuple of ServoCalibration
        One per actuator, in the order of ``values``.
    times : ndarray (S,)
        When each pose is sent, seconds from the first.
    values : dict[str, ndarray (S,)]
        Actuator values of each pose.
    pulses : dict[int, ndarray (S,)]
        Pulse widths (µs, int64) by channel.
    """

    mechanism: str
    gait: str | None
    calibrations: tuple[ServoCalibration, ...]
    times: np.ndarray
    values: Mapping[str, np.ndarray]
    pulses: Mapping[int, np.ndarray]

    def __len__(self) -> int:
        return len(self.times)

    def command(self, index: int) -> dict[int, int]:
        """The pose ``index`` as ``{channel: us}`` (channels in increasing order)."""
        return {ch: int(self.pulses[ch][index]) for ch in sorted(self.pulses)}

    def transcript(self) -> list[dict[str, Any]]:
        """Backend-neutral list of ``{"t": s, "pulses": {"CHANNEL": us}}`` (the ``drive --json`` key)."""
        channels = sorted(self.pulses)
        columns = [self.pulses[ch].tolist() for ch in channels]
        return [{"t": round(float(t), 9), "pulses": {str(ch): col[i] for ch, col in zip(channels, columns)}}
                for i, t in enumerate(self.times.tolist())]


def _assembly_plan(mechanism: Mechanism):
    from topo.kinematics.assembly import assembly_plan

    return assembly_plan(mechanism)


def _gait_times(gait: Gait, actuators: list[str], rate: float, cycles: int) -> np.ndarray:
    """The rate grid of :func:`topo.kinematics.gaits.sample`, every key frame and the end, sorted, once each."""
    grid, _ = sample(gait, actuators, rate, cycles)
    keys = (frame_times(gait)[None, :] + gait.period * np.arange(cycles)[:, None]).ravel()
    times = np.sort(np.concatenate([grid, keys, [cycles * gait.period]]))
    keep = np.concatenate([[True], np.diff(times) > _SAME_TIME_S])
    return times[keep]


def _frame_of(gait: Gait, t: float) -> tuple[int, bool]:
    """Index of the frame starting the segment at ``t``, and whether ``t`` is that frame."""
    n = len(gait.frames)
    phase = (t % gait.period) / gait.period * n
    index = int(np.floor(phase + 1e-9)) % n
    return index, abs(phase - round(phase)) < 1e-9


def plan_gait(mechanism: Mechanism, gait: str, *, rate: float = DEFAULT_RATE_HZ, cycles: int = 1,
              plan=None) -> Schedule:
    """Plan and check every pose of a gait (nothing is sent).

    Parameters
    ----------
    mechanism : Mechanism
    gait : str
        Name of a gait of the mechanism.
    rate : float
        Poses per second between key frames (default 50).
    cycles : int
        Periods to play (default 1).
    plan : AssemblyPlan, optional
        The mechanism's assembly plan (built when not given).

    Raises
    ------
    UsageError
        Unknown gait, rate or cycles not positive (status 2).
    MechanismFileError
        An actuator without a servo, or a servo too slow for the gait (status 2).
    UnreachableError
        A pose, key frame or interpolated, cannot be assembled (status 3).
    """
    if int(cycles) != cycles or cycles < 1:
        raise UsageError(f"--cycles must be a whole number of at least 1, got {cycles!r}")
    try:
        chosen = mechanism.gait(gait)
    except KeyError:
        names = ", ".join(g.name for g in mechanism.gaits) or "none"
        raise UsageError(f"{mechanism.name} has no gait {gait!r} (gaits: {names})") from None
    actuators = list(chosen.frames[0])
    calibrations = calibrations_for(mechanism, actuators)
    _check_slew(mechanism, chosen, calibrations)

    times = _gait_times(chosen, actuators, rate, int(cycles))
    values = interpolate(chosen, actuators, times)
    _check_assembly(mechanism, plan, values,
                    lambda i: f" at t = {times[i]:.6g} s, {_where(chosen, times[i])}",
                    lambda i: mechanism.location(f"gaits.{chosen.name}.frames.{_frame_of(chosen, times[i])[0]}"),
                    f"gait {chosen.name!r}", path=True)
    speeds = rates(chosen, actuators, times)
    for name in speeds:  # the last command ends the drive: continuous servos stop there
        speeds[name][-1] = 0.0
    return Schedule(mechanism.name, chosen.name, calibrations, times, values,
                    {c.channel: command_pulses(c, values[c.actuator], speeds[c.actuator]) for c in calibrations})


def plan_pose(mechanism: Mechanism, settings: Mapping[str, float], *, plan=None) -> Schedule:
    """Plan and check one pose (``topo drive --set J=V ...``); unset actuators keep their reference values.

    Raises
    ------
    UsageError
        An unknown actuator or a value outside its range or servo (status 2).
    MechanismFileError
        An actuator without a servo (status 2).
    UnreachableError
        The pose cannot be assembled (status 3).
    """
    plan = plan if plan is not None else _assembly_plan(mechanism)
    actuators = list(plan.actuators)
    unknown = [name for name in settings if name not in actuators]
    if unknown:
        raise UsageError(f"{', '.join(map(repr, unknown))} {'is' if len(unknown) == 1 else 'are'} not "
                         f"an actuator; the actuators are {', '.join(actuators)}")
    calibrations = calibrations_for(mechanism, actuators)
    turning = [c.actuator for c in calibrations if c.continuous and c.actuator in settings]
    if turning:
        raise UsageError(f"{', '.join(turning)} turns a continuous-rotation servo, which has no position to be "
                         "sent to: play a gait to turn it (a pose holds it still)")
    values = {a: np.array([float(settings.get(a, plan.reference_inputs[a]))]) for a in actuators}
    problems = [text for c in calibrations for text in value_problems(mechanism, c, values[c.actuator])]
    if problems:
        raise UsageError("; ".join(problems))
    _check_assembly(mechanism, plan, values, lambda i: "", lambda i: None, "the pose")
    return Schedule(mechanism.name, None, calibrations, np.zeros(1), values,
                    {c.channel: command_pulses(c, values[c.actuator]) for c in calibrations})


def play(schedule: Schedule, backend: Backend, clock: Clock | None = None) -> int:
    """Attach the servos and send every pose at its time; return the poses sent.

    The backend must be open; use it as a context manager so that it stops
    on errors and Ctrl-C. When the host falls behind (a slow link), poses
    are sent late rather than dropped.
    """
    clock = clock if clock is not None else SystemClock()
    backend.attach(schedule.calibrations)
    start = clock.now()
    sent = 0
    for index, t in enumerate(schedule.times.tolist()):
        clock.sleep(start + t - clock.now())
        backend.move(schedule.command(index))
        sent += 1
    return sent


# -- checks ----------------------------------------------------------------
def _where(gait: Gait, t: float) -> str:
    index, exact = _frame_of(gait, t)
    n = len(gait.frames)
    if exact:
        return f"frame {index + 1}"
    return f"between frames {index + 1} and {(index + 1) % n + 1}"


def _check_slew(mechanism: Mechanism, gait: Gait, calibrations: tuple[ServoCalibration, ...]) -> None:
    """Refuse segments that ask a servo to turn faster than it can."""
    n = len(gait.frames)
    step_s = gait.period / n
    problems = []
    for calib in calibrations:
        keys = key_values(gait, calib.actuator, revolute=False)  # as played: unwrapped, turning cranks too
        if calib.continuous:
            speed = np.abs(np.diff(keys)) / step_s
            too_fast = np.flatnonzero(speed > calib.max_speed_deg_per_s * (1 + 1e-12))
            if too_fast.size:
                i = int(too_fast[np.argmax(speed[too_fast])])
                line, col = mechanism.location(f"gaits.{gait.name}.frames.{i}")
                problems.append(Problem(
                    mechanism.source, line, col,
                    f"{calib.actuator} turns {abs(keys[i + 1] - keys[i]):g} deg from frame {i + 1} to frame "
                    f"{(i + 1) % n + 1} of gait {gait.name!r} in {step_s:g} s ({speed[i]:.4g} deg/s), faster than "
                    f"its continuous-rotation servo's max_speed_deg_per_s {calib.max_speed_deg_per_s:g}"))
            continue
        degrees = servo_degrees(calib, keys[:-1])
        speed = np.abs(servo_degrees(calib, keys[1:]) - degrees) / step_s
        too_fast = np.flatnonzero(speed > calib.slew_deg_per_s)
        if not too_fast.size:
            continue
        i = int(too_fast[np.argmax(speed[too_fast])])      # the worst segment speaks for all
        line, col = mechanism.location(f"gaits.{gait.name}.frames.{i}")
        need = gait.period * speed[i] / calib.slew_deg_per_s
        more = f"; {too_fast.size - 1} more segment{'s' if too_fast.size > 2 else ''} too" \
            if too_fast.size > 1 else ""
        problems.append(Problem(
            mechanism.source, line, col,
            f"{calib.actuator} turns its servo {speed[i] * step_s:g} deg from frame "
            f"{i + 1} to frame {(i + 1) % n + 1} of gait {gait.name!r} in {step_s:g} s "
            f"({speed[i]:.4g} deg/s), faster than its slew_deg_per_s {calib.slew_deg_per_s:g}{more}: "
            f"the linkage would lag through unsolved poses (a period of {need:.3g} s or more would do)"))
    if problems:
        raise MechanismFileError(problems)


def _check_assembly(mechanism: Mechanism, plan, values, describe, locate, what: str,
                    path: bool = False) -> None:
    """Solve every pose at once (as a path for a gait); refuse all of them if one does not assemble.

    ``describe(i)`` says where pose ``i`` is (" at t = ... s, frame 2"),
    ``locate(i)`` gives its (line, column) in the file or None. The reason is
    the assembly plan's own (:meth:`AssemblyPlan.failure`): the first loop at
    fault, unreachable, indeterminate or on another branch.
    """
    plan = plan if plan is not None else _assembly_plan(mechanism)
    solution = plan.solve(values, path=path)
    bad = np.flatnonzero(~np.asarray(solution.reachable, dtype=bool))
    if not bad.size:
        return
    i = int(bad[0])
    reason = plan.failure(solution, i)
    spot = locate(i)
    prefix = f"{mechanism.source}:{spot[0]}:{spot[1]}: " if spot is not None else ""
    count = f"{bad.size} of {len(solution.reachable)} poses fail, " if len(solution.reachable) > 1 else ""
    raise UnreachableError(f"{prefix}{what} cannot be assembled{describe(i)}: {reason}; {count}nothing was sent",
                           loop=reason.loop, gap=reason.gap)
