"""Boards for the protocol tests: the Python emulator or the real firmware in simavr, one interface.

Both sit behind a real pseudo-terminal that the host opens with pyserial;
the same faults exist for both (garbled frames each way, a board that never
answers or stops answering). What each board received and sent is read back
from the board side: the emulator's log, or the simulator's trace.
"""

from __future__ import annotations

from hardware.emulators.avr import AvrBoard, Trace
from hardware.emulators.topo_servo import TopoServoEmulator
from hardware.protocol import Frame, FrameError, parse

#: Host options per board: the simulator runs beside the whole test suite on
#: a busy machine, so it gets more time per reply than the in-process emulator.
FAST = {"python": {"timeout": 0.1, "connect_timeout": 0.6},
        "avr": {"timeout": 0.3, "connect_timeout": 3.0}}


class RecordingEmulator(TopoServoEmulator):
    """The Python emulator, keeping what it sent."""

    def __init__(self, **options):
        super().__init__(**options)
        self.sent = bytearray()

    def send(self, data: bytes) -> None:
        self.sent += data
        super().send(data)


class EmulatorBoard:
    """The Python emulator of the sketch."""

    kind = "python"

    def __init__(self, **faults):
        self.emulator = RecordingEmulator(**faults).start()
        self.port = self.emulator.port
        self.fast = FAST["python"]

    def received(self) -> bytes:
        with self.emulator.lock:
            return bytes(self.emulator.received)

    def sent(self) -> bytes:
        with self.emulator.lock:
            return bytes(self.emulator.sent)

    def unplug(self) -> None:
        self.emulator.unplug()

    def close(self) -> None:
        self.emulator.close()


class FirmwareBoard:
    """The sketch's firmware in simavr; ``silent`` and ``hang_after`` cut its serial line."""

    kind = "avr"

    def __init__(self, build, *, silent: bool = False, hang_after: int | None = None,
                 corrupt_requests: tuple[int, ...] = (), corrupt_replies: tuple[int, ...] = (),
                 resets_on_open: bool = False):
        assert not resets_on_open, "the simulated UNO has no DTR reset: it keeps running when the port opens"
        cut = 0 if silent else hang_after
        self.avr = AvrBoard(build.elf, build.harness, corrupt_requests=corrupt_requests,
                            corrupt_replies=corrupt_replies, cut_after=cut).start()
        self.port = self.avr.port
        self.fast = FAST["avr"]
        self.build = build

    def trace(self) -> Trace:
        return self.avr.trace()

    def received(self) -> bytes:
        return self.trace().received()

    def sent(self) -> bytes:
        return self.trace().sent()

    def unplug(self) -> None:
        self.avr.unplug()

    def close(self) -> None:
        status, messages = self.avr.close(), self.avr.stderr()
        self.avr.remove_trace()
        assert status == 0, f"the simulated firmware ended with status {status}: {messages}"


def frames(data: bytes) -> list[Frame]:
    """The valid frames in a byte stream (noise and '!' between them skipped)."""
    found = []
    for line in data.split(b"\n"):
        start = line.find(b"$")
        if start < 0:
            continue
        try:
            found.append(parse(line[start:] + b"\n"))
        except FrameError:
            continue
    return found


def host_words(board) -> list[str]:
    """The words of the valid frames the board received, in order."""
    return [f.word for f in frames(board.received())]
