"""One GUI session: the poses asked for, the gait playing, the emergency stop.

A :class:`Controller` holds everything the page's requests act on, behind
one lock, so that every request thread of the server and the gait player
thread share one backend safely (a serial backend has one frame in flight
at a time). It is a consumer of solutions: each pose is solved with the
mechanism's assembly plan, and only a pose that assembles in the reference
mode, within every actuator range and servo limit, is sent.

State machine of the session::

    armed ──estop──▶ stopped (servos detached; poses drawn, never sent)
      ▲                 │
      └────resume───────┘ (servos attached again)

    gait: stopped ──play──▶ playing ──pause──▶ paused ──play──▶ playing
                                 └──stop / estop / manual pose / fault──▶ stopped or paused

Before a gait plays, the whole cycle (key frames and interpolated steps) is
solved; if any step cannot be assembled nothing is sent. A manual pose
pauses a playing gait: the user takes over.

Examples
--------
>>> from topo.loader import load
>>> session = Controller(load("lizard"))       # no backend: poses drawn, not sent
>>> state = session.set_pose({"R1": 120.0})
>>> state["fault"], state["sent"], round(state["pose"]["inputs"]["R1"], 6)
(None, None, 120.0)
>>> state = session.set_pose({"R1": 160.0, "R5": 0.0})
>>> state["fault"]["loops"]
['L1']
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from hardware.calibration import calibrations_for, command_pulses
from solvers.base import Status
from topo.errors import HardwareError, UnreachableError, UsageError
from topo.gui.scene import describe, slider_specs
from topo.kinematics.assembly import assembly_plan
from topo.kinematics.gaits import check_assembles, interpolate, rates
from topo.model import Mechanism

__all__ = ["Controller", "GAIT_TICK", "GAIT_CHECK_RATE"]

#: Seconds between two pose commands of a playing gait (25 Hz).
GAIT_TICK = 0.04
#: Poses per second of a gait cycle solved before it plays (each played step is solved again).
GAIT_CHECK_RATE = 200.0


class Controller:
    """The shared state of a GUI session (thread-safe).

    Parameters
    ----------
    mechanism : Mechanism
    backend : hardware backend, optional
        An opened backend (``hardware.open_backend``); None draws poses
        without sending them. The controller attaches the servos in
        :meth:`attach` and sends STOP in :meth:`close`; the caller closes
        the backend.
    backend_name : str, optional
        How the page names the backend (``"fake"``, ``"arduino"``).
    plan : AssemblyPlan, optional
        Reused when given, else built from the mechanism.
    """

    def __init__(self, mechanism: Mechanism, backend=None, *, backend_name: str | None = None,
                 plan=None, tick: float = GAIT_TICK):
        self.mechanism = mechanism
        self.backend = backend
        self.backend_name = backend_name if backend is not None else None
        self.plan = plan if plan is not None else assembly_plan(mechanism)
        self.tick = float(tick)
        self._lock = threading.RLock()
        self._estop = threading.Event()
        self._scene: dict[str, Any] | None = None
        self._seq = 0
        self._closed = False
        self._error: str | None = None
        names = self.plan.actuators
        self._requested = {n: float(v) for n, v in self.plan.reference_inputs.items() if n in names}
        self._specs = {s["name"]: s for s in slider_specs(mechanism, names, self._requested)}
        self._calibrations = ()
        if backend is not None:
            # Every actuator needs a servo: a file error (status 2) before anything is sent.
            self._calibrations = calibrations_for(mechanism, names)
        self._pose = self._solve(self._requested)[0]
        self._fault: dict[str, Any] | None = None
        self._sent: dict[int, int] | None = None
        self._message = "reference pose; move a slider to drive" + ("" if backend else " (preview: nothing is sent)")
        self._gait = {"name": mechanism.gaits[0].name if mechanism.gaits else None,
                      "state": "stopped", "speed": 1.0, "phase": 0.0}
        self._player: threading.Thread | None = None
        self._halt = threading.Event()

    # -- scene and state -------------------------------------------------
    def scene(self) -> dict[str, Any]:
        """The static scene of the page (see :mod:`topo.gui.scene`), built once."""
        with self._lock:
            if self._scene is None:
                self._scene = describe(self.mechanism, self.plan, backend=self.backend_name)
            return self._scene

    def state(self) -> dict[str, Any]:
        """The session as the page shows it (JSON-ready).

        Keys: ``seq`` (changes whenever the pose or a message does),
        ``pose`` (the last pose that assembled: inputs, joints, points),
        ``requested`` (the actuator values last asked for), ``fault`` (None,
        or the ``loops`` at fault with their ``gaps`` and a ``reason``),
        ``sent`` (channel -> pulse of the last command the backend
        accepted, or None), ``message``, ``estop``, ``gait`` (name, state,
        speed, phase) and ``backend`` (connected, device, last_error).
        """
        with self._lock:
            return {
                "seq": self._seq,
                "pose": self._pose,
                "requested": dict(self._requested),
                "fault": self._fault,
                "sent": None if self._sent is None else {str(k): v for k, v in self._sent.items()},
                "message": self._message,
                "estop": self._estop.is_set(),
                "gait": dict(self._gait),
                "backend": self._backend_state(),
            }

    def _backend_state(self) -> dict[str, Any]:
        if self.backend is None:
            return {"connected": False, "device": None, "last_error": self._error}
        state = dict(self.backend.state)
        state["last_error"] = state.get("last_error") or self._error
        return {"connected": bool(state.get("connected")), "device": state.get("device"),
                "last_error": state.get("last_error")}

    def _changed(self, message: str) -> None:
        self._message = message
        self._seq += 1

    # -- poses --------------------------------------------------------------
    def _checked(self, values: Mapping[str, Any]) -> dict[str, float]:
        """Actuator values merged over the last request; bad input is a UsageError."""
        if not isinstance(values, Mapping):
            raise UsageError("'inputs' must be an object of actuator values")
        merged = dict(self._requested)
        specs = self._specs
        for name, value in values.items():
            if name not in specs:
                raise UsageError(f"unknown actuator {name!r} (actuators: {', '.join(specs)})")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise UsageError(f"{name}: value must be a finite number, not {value!r}")
            lo, hi = specs[name]["min"], specs[name]["max"]
            if not lo <= value <= hi:
                raise UsageError(f"{name}={value:g} is outside its range [{lo:g}, {hi:g}]")
            merged[name] = float(value)
        return merged

    def _solve(self, values: Mapping[str, float]) -> tuple[dict[str, Any], dict[str, Any] | None]:
        """Solve one pose: (pose, fault). The fault is None when it may be sent."""
        solution = self.plan.solve({n: np.array([v]) for n, v in values.items()})
        pose = solution.pose(0)
        error = self.plan.failure(solution, 0)   # None: every loop closed in the reference mode
        if error is None:
            return pose, None
        # The loops at fault themselves, not those that merely build on them.
        loops = [lid for lid, status in solution.status.items()
                 if int(status[0]) not in (Status.CLOSED, Status.UPSTREAM)]
        gaps = {lid: float(solution.gap[lid][0]) for lid in loops}
        return pose, {"loops": loops, "gaps": gaps, "reason": str(error)}

    def _pulses(self, values: Mapping[str, float],
                speeds: Mapping[str, float] | None = None) -> tuple[dict[int, int], str | None]:
        """Channel -> pulse width for the calibrated actuators, or why not.

        A continuous-rotation servo is sent its speed along the gait playing
        (``speeds``), and held still (``stop_us``) for a pose set by hand.
        """
        pulses = {}
        for calibration in self._calibrations or self.mechanism.hardware:
            if calibration.actuator not in values:
                continue
            value = values[calibration.actuator]
            if not calibration.accepts(value):
                deg = calibration.servo_deg(value)
                return {}, (f"{calibration.actuator}={value:g} needs servo angle {deg:g}, outside "
                            f"[{calibration.min_deg:g}, {calibration.max_deg:g}]")
            speed = (speeds or {}).get(calibration.actuator, 0.0)
            pulses[calibration.channel] = int(command_pulses(calibration, [value], [speed])[0])
        return pulses, None

    def _apply(self, values: dict[str, float], origin: str, speeds: Mapping[str, float] | None = None) -> bool:
        """Solve ``values`` and send them if they may be sent; True when sent.

        Called with the lock held.
        """
        self._requested = values
        described = ", ".join(f"{n}={v:.1f}" for n, v in values.items())
        pose, fault = self._solve(values)
        pulses, limit = self._pulses(values, speeds)
        if fault is None and limit is not None:
            fault = {"loops": [], "gaps": {}, "reason": limit}
        self._fault = fault
        if fault is not None:
            self._changed(f"{origin}: {fault['reason']}; not sent")
            return False
        self._pose = pose
        if self._estop.is_set():
            self._changed(f"{origin} {described}: emergency stop engaged; not sent (re-attach to drive)")
            return False
        if self.backend is None:
            self._changed(f"{origin} {described}: drawn (preview, nothing is sent)")
            return False
        try:
            self.backend.move(pulses)
        except (HardwareError, UsageError) as exc:  # refused on the host or by the device
            self._error = str(exc)
            self._changed(f"{origin} {described}: backend error: {exc}")
            return False
        self._sent = pulses
        self._changed(f"{origin} {described}: sent")
        return True

    def set_pose(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Solve and send a pose asked for by the page; returns :meth:`state`.

        Actuators not named keep their last value. A playing gait pauses.
        """
        if self._gait["state"] == "playing":
            self._stop_player("paused")
        with self._lock:
            self._apply(self._checked(values), "pose")
        return self.state()

    # -- hardware lifecycle ------------------------------------------------
    def attach(self) -> dict[str, Any]:
        """Attach the servos (at start, and to resume after an emergency stop)."""
        with self._lock:
            if self.backend is not None:
                try:
                    self.backend.attach(self._calibrations)
                except HardwareError as exc:
                    self._error = str(exc)
                    self._changed(f"cannot attach the servos: {exc}")
                    return self.state()
            self._estop.clear()
            self._changed("servos attached; move a slider to send a pose" if self.backend
                          else "preview: poses are drawn, not sent")
        return self.state()

    resume = attach

    def emergency_stop(self) -> dict[str, Any]:
        """Stop any gait and send STOP at once; nothing is sent until :meth:`resume`."""
        self._estop.set()  # before the lock: a gait step waiting for it will not send
        self._stop_player("stopped")
        with self._lock:
            text = "EMERGENCY STOP: servos detached; nothing is sent until re-attached"
            if self.backend is not None:
                try:
                    self.backend.stop()
                except HardwareError as exc:
                    self._error = str(exc)
                    text = f"EMERGENCY STOP: the backend failed to stop: {exc}"
            self._changed(text)
        return self.state()

    def close(self) -> None:
        """End the session: stop any gait and send STOP (idempotent)."""
        self._estop.set()
        self._stop_player("stopped")
        with self._lock:
            if self._closed:
                return
            self._closed = True
            if self.backend is not None:
                try:
                    self.backend.stop()
                except HardwareError as exc:
                    self._error = str(exc)
            self._changed("server closed: STOP sent")

    # -- gaits ---------------------------------------------------------------
    def _known_gait(self, name: str):
        try:
            return self.mechanism.gait(name)
        except KeyError:
            known = ", ".join(g.name for g in self.mechanism.gaits) or "none"
            raise UsageError(f"unknown gait {name!r} (gaits: {known})") from None

    def gait(self, action: str, name: str | None = None, speed: float | None = None) -> dict[str, Any]:
        """``play``, ``pause``, ``stop`` or set the ``speed`` of a gait; returns :meth:`state`."""
        if speed is not None:
            if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not 0.05 <= speed <= 10:
                raise UsageError(f"speed must be a number in [0.05, 10], not {speed!r}")
            with self._lock:
                self._gait["speed"] = float(speed)
        if action == "speed":
            return self.state()
        if action in ("pause", "stop"):
            self._stop_player("paused" if action == "pause" and self._gait["state"] != "stopped" else "stopped")
            with self._lock:
                if action == "stop":
                    self._gait["phase"] = 0.0
                self._changed(f"gait {self._gait['name']} {self._gait['state']}")
            return self.state()
        if action != "play":
            raise UsageError(f"unknown gait action {action!r} (play, pause, stop, speed)")
        chosen = name or self._gait["name"]
        if chosen is None:
            raise UsageError(f"{self.mechanism.name} has no gaits")
        gait = self._known_gait(chosen)
        self._stop_player(self._gait["state"] if self._gait["state"] != "playing" else "paused")
        with self._lock:
            if chosen != self._gait["name"]:
                self._gait.update(name=chosen, phase=0.0)
            try:
                # The whole cycle, key frames and steps, before anything is sent.
                check_assembles(self.mechanism, gait, rate=GAIT_CHECK_RATE)
            except UnreachableError as exc:
                loops = [exc.loop] if exc.loop else []
                self._fault = {"loops": loops, "gaps": {exc.loop: exc.gap} if exc.loop else {},
                               "reason": str(exc)}
                self._changed(f"{exc}; nothing sent")
                return self.state()
            if self._estop.is_set():
                self._changed(f"gait {chosen}: emergency stop engaged; re-attach to play")
                return self.state()
            self._gait["state"] = "playing"
            self._halt.clear()
            self._player = threading.Thread(target=self._play, args=(gait,), name="topo-gui-gait", daemon=True)
            self._changed(f"gait {chosen} playing")
            self._player.start()
        return self.state()

    def _play(self, gait) -> None:
        """Player thread: one interpolated pose per tick until halted or a fault."""
        names = list(self._requested)
        last = time.monotonic()
        while not self._halt.is_set():
            with self._lock:
                if self._halt.is_set() or self._estop.is_set():
                    return
                now = time.monotonic()
                phase = (self._gait["phase"] + (now - last) * self._gait["speed"] / gait.period) % 1.0
                last = now
                self._gait["phase"] = phase
                values = interpolate(gait, names, phase * gait.period)
                speeds = rates(gait, names, phase * gait.period)
                # Each step is solved again before it is sent: a fault pauses the gait.
                if not self._apply({n: float(values[n]) for n in names}, f"gait {gait.name}",
                                   {n: float(speeds[n]) * self._gait["speed"] for n in names}):
                    self._gait["state"] = "paused"
                    self._seq += 1
                    return
            self._halt.wait(self.tick)

    def _stop_player(self, new_state: str) -> None:
        """Halt the player thread (never called with the lock held) and set the gait state."""
        self._halt.set()
        player = self._player
        if player is not None and player is not threading.current_thread():
            player.join()
        with self._lock:
            self._player = None
            if self._gait["state"] != new_state:
                self._gait["state"] = new_state
                self._seq += 1
