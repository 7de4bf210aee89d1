"""The backend base class and the registry that picks a backend by name or URL.

A backend is one way of making servos move: the ``fake`` device in memory,
the ``arduino`` board running the topo sketch, or a board running the stock
``firmata``. They share one small lifecycle, owned by :class:`Backend`::

    open() -> attach(calibrations) -> move({channel: us}) ... -> stop() -> close()

and are context managers (``__exit__`` stops and closes, also on errors and
Ctrl-C). The base class does the host-side checks every backend shares, so
they behave alike: a channel must be attached before it moves, and a pulse
must lie within the limits it was attached with (refused with a
:class:`~topo.errors.UsageError`, status 2, before anything is sent). A
backend subclass adds what its device can and cannot store
(:meth:`Backend.check`) and the I/O.

Backends are chosen like pyserial's ``serial_for_url``: by name with a
separate port (``open_backend("arduino", port="/dev/ttyACM0")``) or by URL
(``"arduino:///dev/ttyACM0"``, ``"firmata://COM3"``, ``"fake://"``); what
follows ``://`` is handed to :func:`serial.serial_for_url`, so pyserial URLs
such as ``socket://host:port`` work too. Names map to classes through a
registry (:func:`register_backend`); an unknown name is an error, never a
fallback.

Examples
--------
>>> from topo.model import ServoCalibration
>>> with open_backend("fake://") as robot:
...     robot.attach([ServoCalibration("R1", channel=0, pin=3)])
...     robot.move({0: 1500})
...     robot.state["connected"], robot.state["attached"]
(True, [0])
>>> robot.state["connected"]
False
>>> open_backend("arduino")
Traceback (most recent call last):
    ...
topo.errors.UsageError: backend 'arduino' needs a port, or the URL arduino://PORT ('topo ports' lists them)
"""

from __future__ import annotations

import abc
import functools
import importlib
import warnings
from collections.abc import Callable, Iterable, Mapping
from importlib import metadata
from types import TracebackType
from typing import Any, ClassVar, TypeVar

from topo.errors import HardwareError, TopoError, UnknownNameError, UsageError, printable
from topo.model import ServoCalibration

from .calibration import avr_limit_problems

T = TypeVar("T")

__all__ = [
    "Backend",
    "open_backend",
    "backend_class",
    "backend_names",
    "register_backend",
    "split_url",
]


class Backend(abc.ABC):
    """Base class of the hardware backends: lifecycle, state and shared checks.

    Subclasses set :attr:`name` (and :attr:`needs_port`, :attr:`option_names`)
    and implement ``_open`` (return a description of the device),
    ``_attach``, ``_move``, ``_stop`` and ``_close``; they may extend
    :meth:`check` and :meth:`keepalive`.

    Parameters
    ----------
    port : str, optional
        Serial port or pyserial URL (serial backends only).
    """

    name: ClassVar[str] = ""
    needs_port: ClassVar[bool] = False
    option_names: ClassVar[tuple[str, ...]] = ()

    def __init__(self, port: str | None = None):
        if self.needs_port and not port:
            raise UsageError(f"backend {self.name!r} needs a port, or the URL {self.name}://PORT "
                             "('topo ports' lists them)")
        if not self.needs_port and port:
            raise UsageError(f"backend {self.name!r} takes no port (given {port!r})")
        self.port = port
        self._connected = False
        self._device: str | None = None
        self._last_error: str | None = None
        self._attached: dict[int, ServoCalibration] = {}

    # -- lifecycle -------------------------------------------------------
    def open(self) -> Backend:
        """Connect to the device (handshake included); a no-op when connected."""
        if not self._connected:
            self._device = printable(self._guard(self._open))   # the device's own words, escaped
            self._connected = True
        return self

    def check(self, calibrations: Iterable[ServoCalibration]) -> list[tuple[ServoCalibration, str]]:
        """Problems that make this backend refuse ``calibrations``, nothing sent.

        Each problem is ``(calibration, message)``, so a caller can locate it
        in the mechanism file (``m.location("hardware." + c.actuator)``).
        The default: channels and pins used once, limits the AVR Servo library
        can store.
        """
        problems: list[tuple[ServoCalibration, str]] = []
        channels: dict[int, str] = {}
        pins: dict[int, str] = {}
        for calib in calibrations:
            if calib.channel in channels:
                problems.append((calib, f"channel {calib.channel} is also used by {channels[calib.channel]!r}"))
            if calib.pin in pins:
                problems.append((calib, f"pin {calib.pin} is also used by {pins[calib.pin]!r}"))
            channels.setdefault(calib.channel, calib.actuator)
            pins.setdefault(calib.pin, calib.actuator)
            problems += [(calib, text) for text in self._limit_problems(calib)]
        return problems

    def attach(self, calibrations: Iterable[ServoCalibration]) -> None:
        """Attach one channel per calibration (pin and pulse limits).

        Raises
        ------
        UsageError
            If :meth:`check` finds problems (nothing is sent).
        HardwareError
            If the device refuses or does not answer.
        """
        calibrations = tuple(calibrations)
        self._require_open()
        problems = self.check(calibrations)
        if problems:
            raise UsageError("; ".join(f"hardware of {c.actuator!r}: {text}" for c, text in problems))
        self._guard(self._attach, calibrations)
        self._attached.update({c.channel: c for c in calibrations})

    def move(self, pulses: Mapping[int, int]) -> None:
        """Set the pulse widths (µs) of attached channels, all in one command.

        Raises
        ------
        UsageError
            A channel is not attached or a pulse lies outside its limits
            (checked on the host; nothing is sent).
        HardwareError
            The device refused, stopped answering or was unplugged.
        """
        self._require_open()
        pulses = {int(ch): int(us) for ch, us in pulses.items()}
        for ch, us in pulses.items():
            calib = self._attached.get(ch)
            if calib is None:
                raise UsageError(f"channel {ch} is not attached (attached: {sorted(self._attached) or 'none'})")
            if not calib.min_us <= us <= calib.max_us:
                raise UsageError(f"pulse {us} us for channel {ch} ({calib.actuator}) is outside its "
                                 f"limits {calib.min_us}..{calib.max_us} us")
        if pulses:
            self._guard(self._move, pulses)

    def keepalive(self) -> None:  # noqa: B027 - an optional hook, not abstract
        """Tell the device the host is alive when idle (default: nothing to do)."""

    def stop(self) -> None:
        """Detach every channel now (servos go limp); a no-op when not connected."""
        if self._connected:
            try:
                self._guard(self._stop)
            finally:
                self._attached.clear()

    def close(self) -> None:
        """Close the connection (without stopping: see :meth:`stop`); idempotent."""
        if self._connected:
            self._connected = False
            self._guard(self._close)

    def __enter__(self) -> Backend:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        try:
            if self._connected:
                try:
                    self.stop()
                except TopoError:
                    if exc_type is None:
                        raise
                    # Keep the error in flight; this one is in state["last_error"].
        finally:
            self.close()

    @property
    def state(self) -> dict[str, Any]:
        """``connected``, ``device``, ``last_error`` (plus ``backend``, ``port``, ``attached``)."""
        return {"backend": self.name, "port": self.port, "connected": self._connected,
                "device": self._device, "last_error": self._last_error,
                "attached": sorted(self._attached)}

    def __repr__(self) -> str:
        where = f" {self.port}" if self.port else ""
        status = "open" if self._connected else "closed"
        return f"<{type(self).__name__}{where} {status}>"

    # -- for subclasses -------------------------------------------------
    def _limit_problems(self, calibration: ServoCalibration) -> list[str]:
        return avr_limit_problems(calibration)

    def _require_open(self) -> None:
        if not self._connected:
            raise HardwareError(f"{self.name} backend is not open")

    def _guard(self, method: Callable[..., T], *args: Any) -> T:
        try:
            return method(*args)
        except TopoError as exc:
            self._last_error = str(exc)
            raise

    @abc.abstractmethod
    def _open(self) -> str:
        """Connect and hand-shake; return a description of the device."""

    @abc.abstractmethod
    def _attach(self, calibrations: tuple[ServoCalibration, ...]) -> None:
        """Attach the checked calibrations on the device."""

    @abc.abstractmethod
    def _move(self, pulses: dict[int, int]) -> None:
        """Send one pose (channels attached, pulses within limits)."""

    @abc.abstractmethod
    def _stop(self) -> None:
        """Detach every channel on the device."""

    @abc.abstractmethod
    def _close(self) -> None:
        """Release the connection."""

#: Backend name -> class, or "module:Class" imported on first use (keeps
#: pyserial out of programs that only use the fake).
_REGISTRY: dict[str, str | type[Backend]] = {
    "fake": "hardware.fake:FakeBackend",
    "arduino": "hardware.arduino:ArduinoBackend",
    "firmata": "hardware.firmata:FirmataBackend",
}
_BUILTIN = frozenset(_REGISTRY)


#: Entry-point group of third-party backends (``name = "module:Class"``), as ``topo.solvers`` for solvers.
ENTRY_POINT_GROUP = "topo.hardware"


@functools.cache
def _load_plugins() -> None:
    """Add the backends of the ``topo.hardware`` entry points (once; never over a registered name)."""
    for entry in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if entry.name.isidentifier():
            _REGISTRY.setdefault(entry.name, entry.value)
        else:  # a broken plug-in must not stop topo: say so and skip it
            warnings.warn(f"topo.hardware entry point {entry.name!r} is not a valid backend name (a URL "
                          "scheme)", RuntimeWarning, stacklevel=2)


def register_backend(name: str, target: str | type[Backend], *, replace: bool = False) -> None:
    """Register a backend class (or ``"module:Class"``) under ``name``, for names and URLs.

    Raises
    ------
    ValueError
        If ``name`` is not an identifier, or is taken and ``replace`` is false.
    """
    _load_plugins()
    if not name.isidentifier():
        raise ValueError(f"backend name {name!r} must be an identifier (it is a URL scheme)")
    if name in _REGISTRY and not replace:
        raise ValueError(f"a backend named {name!r} is already registered")
    _REGISTRY[name] = target


def unregister_backend(name: str) -> None:
    """Remove a registration (the built-in backends cannot be removed)."""
    if name in _BUILTIN:
        raise ValueError(f"{name!r} is a built-in backend")
    _REGISTRY.pop(name, None)


def backend_names() -> list[str]:
    """The registered backend names, in registration order.

    >>> backend_names()[:3]
    ['fake', 'arduino', 'firmata']
    """
    _load_plugins()
    return list(_REGISTRY)


def backend_class(name: str) -> type[Backend]:
    """The class registered under ``name``.

    Raises
    ------
    UnknownNameError
        For an unknown name, with the registered ones (and a close match).
    """
    _load_plugins()
    target = _REGISTRY.get(name)
    if target is None:
        raise UnknownNameError("backend", name, _REGISTRY)
    if isinstance(target, str):
        module, _, attr = target.partition(":")
        target = getattr(importlib.import_module(module), attr)
        _REGISTRY[name] = target
    return target


def split_url(name_or_url: str) -> tuple[str, str | None]:
    """Split ``"scheme://port"`` into ``(scheme, port or None)``; a bare name has no port.

    >>> split_url("arduino:///dev/ttyACM0"), split_url("fake://"), split_url("firmata")
    (('arduino', '/dev/ttyACM0'), ('fake', None), ('firmata', None))
    >>> split_url("arduino://socket://localhost:7777")
    ('arduino', 'socket://localhost:7777')
    """
    scheme, sep, rest = name_or_url.partition("://")
    if not sep:
        return name_or_url, None
    return scheme, rest or None


def open_backend(name_or_url: str, port: str | None = None, *, do_not_open: bool = False,
                 **options: Any) -> Backend:
    """Make the backend named by ``name_or_url`` and open it (unless ``do_not_open``).

    Parameters
    ----------
    name_or_url : str
        ``"fake"``, ``"arduino"``, ``"firmata"`` (or another registered
        name), or a URL ``"NAME://PORT"``.
    port : str, optional
        The serial port, when not given in the URL.
    do_not_open : bool
        Return the backend unopened (as pyserial's ``do_not_open``), e.g. to
        :meth:`Backend.check` calibrations before touching the port.
    **options
        Passed to the backend (``timeout``, ``connect_timeout``, ``clock``...).
    """
    name, url_port = split_url(name_or_url)
    if url_port and port and url_port != port:
        raise UsageError(f"two ports given: {url_port!r} in {name_or_url!r} and {port!r}")
    cls = backend_class(name)
    unknown = sorted(set(options) - set(cls.option_names))
    if unknown:
        raise UsageError(f"backend {name!r} takes no option {', '.join(unknown)} "
                         f"(it takes: {', '.join(cls.option_names) or 'none'})")
    backend = cls(url_port or port, **options)
    if not do_not_open:
        backend.open()
    return backend
