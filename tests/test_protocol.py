"""The topo-servo wire format (hardware.protocol), without I/O."""

from __future__ import annotations

import random

import pytest

from hardware import protocol
from hardware.emulators import topo_servo as emulator
from hardware.protocol import Frame, FrameError, checksum, encode, move_args, next_seq, parse


@pytest.mark.parametrize("sentence, expected", [
    # Textbook NMEA 0183 sentences and their published checksums.
    ("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,", "47"),
    ("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W", "6A"),
    ("GPGLL,5300.97914,N,00259.98174,E,125926,A", "28"),
])
def test_checksum_matches_nmea_references(sentence, expected):
    assert checksum(sentence) == expected
    assert checksum(sentence.encode("ascii")) == expected


def test_encode_layout_and_checksum_by_hand():
    line = encode(42, "MOVE", "0:1500", "3:1266")
    assert line.startswith(b"$42,MOVE,0:1500,3:1266*") and line.endswith(b"\n")
    body = line[1:line.index(b"*")]
    value = 0
    for byte in body:
        value ^= byte
    assert line[-3:-1] == f"{value:02X}".encode()


@pytest.mark.parametrize("seq, word, args", [
    (1, "HELLO", ()), (65535, "ATTACH", ("11", "13", "544", "2400")), (0, "READY", ("topo-servo", "1", "12")),
    (7, "ERR", ("CHECKSUM",)), (300, "MOVE", tuple(f"{c}:{900 + c}" for c in range(12))),
])
def test_round_trip(seq, word, args):
    line = encode(seq, word, *args)
    assert parse(line) == Frame(seq, word, args)
    assert parse(line.replace(b"\n", b"\r\n")) == Frame(seq, word, args)
    assert parse(line.rstrip(b"\n")) == Frame(seq, word, args)


def test_the_emulator_encodes_as_the_host_does():
    # Two independent implementations of the same page agree byte for byte.
    for seq, fields in [(1, ("OK", "topo-servo", 1, 12)), (0, ("WATCHDOG",)), (65535, ("ERR", "RANGE", "x"))]:
        assert emulator._frame(seq, *fields) == encode(seq, *fields)


def test_lower_case_hex_is_accepted():
    line = encode(5, "PING").decode()
    lower = line[:-3] + line[-3:-1].lower() + "\n"
    assert parse(lower.encode()) == Frame(5, "PING")


def test_bad_checksum_keeps_the_seq():
    line = bytearray(encode(123, "MOVE", "0:1500"))
    line[-5] ^= 0x01                           # flip a bit in the last field (before "*XX\n")
    with pytest.raises(FrameError) as caught:
        parse(bytes(line))
    assert caught.value.code == "CHECKSUM" and caught.value.seq == 123


def test_bad_checksum_with_unreadable_seq_is_seq_zero():
    body = "x1,PING"
    with pytest.raises(FrameError) as caught:
        parse(f"${body}*00".encode())
    assert caught.value.code == "CHECKSUM" and caught.value.seq == 0


@pytest.mark.parametrize("line", [
    b"", b"hello", b"$1,PING", b"$1,PING*", b"$1,PING*G1", b"1,PING*1D",
    b"$" + b"9" * 200 + b"*00",                 # too long
])
def test_syntax_errors(line):
    with pytest.raises(FrameError) as caught:
        parse(line)
    assert caught.value.code in ("SYNTAX", "CHECKSUM")


@pytest.mark.parametrize("body", ["70000,PING", "x,PING", "1,", "1"])
def test_valid_checksum_but_bad_fields_is_syntax(body):
    with pytest.raises(FrameError) as caught:
        parse(f"${body}*{checksum(body)}".encode())
    assert caught.value.code == "SYNTAX"


@pytest.mark.parametrize("args", [("a,b",), ("$",), ("x*y",), ("!",), ("",), ("line\nbreak",)])
def test_encode_refuses_reserved_characters(args):
    with pytest.raises(ValueError):
        encode(1, "MOVE", *args)


def test_encode_refuses_bad_seq_and_long_lines():
    with pytest.raises(ValueError):
        encode(65536, "PING")
    with pytest.raises(ValueError):
        encode(-1, "PING")
    with pytest.raises(ValueError):
        encode(1, "MOVE", *[f"{c}:2400" for c in range(20)])


def test_next_seq_wraps_to_one_never_zero():
    seq, seen = 65530, []
    for _ in range(10):
        seq = next_seq(seq)
        seen.append(seq)
    assert seen == [65531, 65532, 65533, 65534, 65535, 1, 2, 3, 4, 5]


def test_move_args_fit_a_line_and_keep_every_channel():
    rng = random.Random(5)
    for _ in range(200):
        pulses = {ch: rng.randint(0, 99999) for ch in rng.sample(range(100), rng.randint(1, 60))}
        chunks = move_args(pulses)
        flat = [item for chunk in chunks for item in chunk]
        assert flat == [f"{ch}:{pulses[ch]}" for ch in sorted(pulses)]
        for chunk in chunks:
            assert len(encode(protocol.MAX_SEQ, "MOVE", *chunk)) <= protocol.MAX_LINE
        # As few frames as fit: the next item would not have fitted the chunk before it.
        for a, b in zip(chunks, chunks[1:], strict=False):
            merged = f"${protocol.MAX_SEQ},MOVE,{','.join(a + b[:1])}*XX\n"
            assert len(merged) > protocol.MAX_LINE


def test_four_servos_are_one_frame():
    assert move_args({0: 1678, 1: 1266, 2: 1266, 3: 1266}) == [("0:1678", "1:1266", "2:1266", "3:1266")]
