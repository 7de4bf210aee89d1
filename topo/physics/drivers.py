"""Drivers: each steers one actuator of a :class:`~topo.physics.simulation.Simulation` before a step.

A driver has one method, ``steer(value, dt)``: given the actuator's target
(degrees for an R pair, a length for a P pair) and the time step, it sets
what pymunk needs so that the step ends at the target.

- :class:`Rotor` and :class:`Slider` move a *kinematic* body (an actuator on
  the ground under the kinematic driver): they set its velocity to close the
  remaining error within one step, so the driven link is exact.
- :class:`Gear` and :class:`Pin` are constraints between two moving links (a
  GearJoint whose phase is the target rotation; a PinJoint whose length is
  the target slide plus a lever): servos, and actuators off the ground.

The two drivers of a simulation
-------------------------------
``driver="kinematic"`` (the default) makes the driven link of an actuator on
the ground a *kinematic* body: each step its angular velocity (or, for a P
actuator, its velocity along the axis) is set to close the remaining error to
the target within that step, so the driven link is exact and the passive links
follow through the constraints. An actuator whose two links both move is a
constraint between them instead: a GearJoint whose phase is the target
relative rotation (R) or a PinJoint of length ``L + d`` between a point far
behind the slider on the slot and the slider (P), again with error bias 0,
and each step the driven body is also turned (or pushed) by the change of
target, since pymunk moves bodies before it solves constraints.

``driver="servo"`` uses those constraints for every actuator, with the driven
link a dynamic body: a first-order position servo with time constant
``servo_time_constant`` (it closes that fraction ``dt / tau`` of its error per
step, through the constraint's ``error_bias``), speed limited by ``max_bias``
(the hardware's ``slew_deg_per_s``, default 300 deg/s) and torque limited by
``max_force`` (``servo_torque``, in the file's units with mass = area at
density 1; unlimited by default). This is a dynamic model: momentum is kept.
With every link dynamic, full error correction on the passive constraints
makes pymunk's iterative solver unstable on a multi-loop mechanism (the
lizard flies apart within a second), so in servo mode they correct a fifth of
their error per step instead; settling still converges to round-off where the
solver converges at all (not for Jansen's and Klann's legs, whose heavy
ternary links oscillate: the check then reports poses still moving).

Examples
--------
>>> import pymunk
>>> body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
>>> Rotor(body, 1.0, 30.0).steer(31.0, 0.5)     # one degree in half a second
>>> round(body.angular_velocity, 6) == round(2 * 0.017453292519943295, 6)
True
"""

from __future__ import annotations

import math
from typing import Any

from topo.model import Joint, JointKind

__all__ = ["Rotor", "Slider", "Gear", "Pin", "motor"]


class Rotor:
    """A kinematic link turning about its ground pivot (cog placed on the pivot)."""

    __slots__ = ("body", "sign", "ref")

    def __init__(self, body: Any, sign: float, ref: float):
        self.body, self.sign, self.ref = body, sign, ref

    def steer(self, value: float, dt: float, ahead: float | None = None) -> None:
        target = self.sign * math.radians(value - self.ref)
        body = self.body
        if ahead is None:
            body.angular_velocity = (target - body.angle) / dt
            return
        # pymunk moves bodies before it solves: the solve should see the turn of the next step
        spin = self.sign * math.radians(ahead - value) / dt
        body.angle = target - spin * dt
        body.angular_velocity = spin


class Slider:
    """A kinematic link sliding along a ground axis (P actuator on the ground)."""

    __slots__ = ("body", "sign", "ref", "axis")

    def __init__(self, body: Any, sign: float, ref: float, axis: tuple[float, float]):
        self.body, self.sign, self.ref, self.axis = body, sign, ref, axis

    def steer(self, value: float, dt: float, ahead: float | None = None) -> None:
        ux, uy = self.axis
        body = self.body
        target = self.sign * (value - self.ref)
        if ahead is None:
            x, y = body.position
            speed = (target - (ux * x + uy * y)) / dt
        else:
            speed = self.sign * (ahead - value) / dt
            start = target - speed * dt
            body.position = (start * ux, start * uy)
        body.velocity = (speed * ux, speed * uy)


def _spin_about(body: Any, point: Any, spin: float) -> None:
    """Add angular velocity ``spin`` to ``body`` about the world ``point`` (which keeps its velocity)."""
    c = body.local_to_world(body.center_of_gravity)
    v = body.velocity
    body.angular_velocity = body.angular_velocity + spin
    body.velocity = (v.x + spin * (point[1] - c.y), v.y - spin * (point[0] - c.x))


class Gear:
    """A GearJoint whose phase is the target rotation of links[1] relative to links[0].

    With ``pivot`` (the kinematic driver) the driven body is also turned
    about the pivot by the change of target over the step: pymunk moves
    bodies before it solves the constraints, so a constraint alone would
    trail its target by one step. The solver's own velocities, which carry
    its corrections, are kept.
    """

    __slots__ = ("joint", "ref", "pivot", "last")

    def __init__(self, joint: Any, ref: float, pivot: tuple[float, float] | None):
        self.joint, self.ref, self.pivot, self.last = joint, ref, pivot, 0.0

    def steer(self, value: float, dt: float, ahead: float | None = None) -> None:
        phase = math.radians(value - self.ref)
        self.joint.phase = phase
        if self.pivot is not None and phase != self.last:
            _spin_about(self.joint.b, self.joint.a.local_to_world(self.pivot), (phase - self.last) / dt)
        self.last = phase


class Pin:
    """A PinJoint of length ``behind + d`` from a point far behind the slider on its slot.

    With ``axis`` (the kinematic driver) the slider is also pushed along the
    axis by the change of target over the step, as for :class:`Gear`.
    """

    __slots__ = ("joint", "ref", "behind", "angle", "last")

    def __init__(self, joint: Any, ref: float, behind: float, axis: tuple[float, float] | None):
        self.joint, self.ref, self.behind, self.last = joint, ref, behind, 0.0
        self.angle = None if axis is None else math.atan2(axis[1], axis[0])

    def steer(self, value: float, dt: float, ahead: float | None = None) -> None:
        slide = value - self.ref
        self.joint.distance = self.behind + slide
        if self.angle is not None and slide != self.last:
            b = self.joint.b
            push = self.joint.a.rotation_vector.rotated(self.angle) * ((slide - self.last) / dt)
            b.velocity = b.velocity + push
        self.last = slide


def motor(pymunk: Any, a: Any, b: Any, pair: Joint, ref: float, at: tuple[float, float], reach: float, *,
          follow: bool) -> Gear | Pin:
    """The constraint driver of actuator ``pair`` between bodies ``a`` and ``b`` (its ``links``).

    An R pair is a GearJoint; a P pair a PinJoint from a point ``reach``
    behind the slider's reference position ``at`` on the slot, along the
    axis, to the slider. With ``follow`` (the kinematic driver) the driven
    body is also moved by each change of target. The caller adds
    ``driver.joint`` to the space and sets its error bias and limits.
    """
    if pair.kind is JointKind.R:
        return Gear(pymunk.GearJoint(a, b, 0.0, 1.0), ref, at if follow else None)
    ax = pair.axis or (1.0, 0.0)
    joint = pymunk.PinJoint(a, b, (at[0] - reach * ax[0], at[1] - reach * ax[1]), at)
    joint.distance = reach
    return Pin(joint, ref, reach, ax if follow else None)
