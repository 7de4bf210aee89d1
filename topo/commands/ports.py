"""List the serial ports present, for ``topo drive --port``.

Boards are recognised by their USB vendor id where it tells (Arduino, and
the USB-serial chips of common clones); an empty list is a normal answer.
"""

from __future__ import annotations

from topo.commands import Output, to_json

#: USB vendor id -> what it usually is on a hobby robot.
KNOWN_VENDORS = {
    0x2341: "Arduino",
    0x2A03: "Arduino",
    0x1A86: "CH340 USB-serial (Arduino clones)",
    0x0403: "FTDI USB-serial",
    0x10C4: "CP210x USB-serial",
}


def configure(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print the ports as JSON")


def describe(port) -> dict:
    """One port (a pyserial ``ListPortInfo``) as a JSON-ready dict."""
    return {"device": port.device, "description": port.description, "hwid": port.hwid,
            "vid": port.vid, "pid": port.pid, "serial_number": port.serial_number,
            "manufacturer": port.manufacturer, "board": KNOWN_VENDORS.get(port.vid)}


def run(args) -> Output:
    from serial.tools import list_ports

    rows = [describe(p) for p in sorted(list_ports.comports(), key=lambda p: p.device)]
    if args.json:
        return Output(to_json(rows))
    if not rows:
        return Output("no serial ports found (is the board plugged in? on Linux, is your user in "
                      "the dialout group?)")
    width = max(len(r["device"]) for r in rows)
    lines = []
    for row in rows:
        board = f"  [{row['board']}]" if row["board"] else ""
        lines.append(f"{row['device']:<{width}}  {row['description']}{board}")
    return Output("\n".join(lines))
