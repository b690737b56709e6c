"""A simulated XBee Pro S2C on a pseudo-terminal, answering what Digi's `digi-xbee` library (and
XCTU) send to a local module: API frames 0x08 AT command / 0x09 AT command queued, answered with
0x88 AT command responses, in API mode 1 (AP=1) or 2 (AP=2, escaped), and the AT command mode of
a module in transparent mode (AP=0): "+++" after and before a guard time of silence (GT) gives
"OK\\r", then "ATxx[value]\\r" lines, "ATCN" leaves.

    mod = SimXbeeModule(firmware="zigbee", ap=1, bd=3)   # a module on 9600 baud, API mode 1
    mod.start(); port = mod.path ...; mod.close()

The UART: the module understands the host only when the baud rate the host set on the port
(the pty's termios speed) is the module's BD; otherwise the bytes are garbage to it and nothing
is answered, as on a real serial line.

Parameters (values as the module returns them, big-endian): what ``digi-xbee``'s
``XBeeDevice.open()`` reads (AP, HV, VR, SH, SL, NI, MY, CE, SM) and the settings
``rfv xbee setup`` writes (BD, AP, D7, D6, ID, CH, SC, CE, DH, DL, MY, MM, NI, JV, EE, AO, RO).
HV 0x2D46 is the XBP24C through-hole module; VR 0x4061 is ZigBee firmware and 0x2003 802.15.4
firmware (digi-xbee tells the protocol from HV and VR). 0x08 applies the value at once (BD and
AP after the response is sent), 0x09 only queues it until AC (or an 0x08); WR saves the applied
values (``saved``), RE restores the defaults. Unknown commands answer status 2, bad values 3.
"""

from __future__ import annotations

import os
import select
import termios
import threading
import time
import tty

from rfv.protocol import xbee
from rfv.sil.air import split_api_frame

# BD value -> baud (S2C: 0..7 standard rates, 8 = 230400)
BD_BAUD = {0: 1200, 1: 2400, 2: 4800, 3: 9600, 4: 19200, 5: 38400, 6: 57600, 7: 115200, 8: 230400}
_TERMIOS_BAUD = {getattr(termios, f"B{b}"): b for b in BD_BAUD.values() if hasattr(termios, f"B{b}")}

STATUS_OK, STATUS_ERROR, STATUS_INVALID_COMMAND, STATUS_INVALID_PARAMETER = 0, 1, 2, 3


def _defaults(firmware: str, serial_low: int) -> dict[str, tuple[bytes, int, int | None, int | None]]:
    """name -> (value, width in bytes (0: string), min, max); min None: read only."""
    zigbee = firmware == "zigbee"
    d = {
        "HV": (b"\x2d\x46", 2, None, None),
        "VR": (b"\x40\x61" if zigbee else b"\x20\x03", 2, None, None),
        "SH": (b"\x00\x13\xa2\x00", 4, None, None),
        "SL": (serial_low.to_bytes(4, "big"), 4, None, None),
        "NP": (bytes((0x00, 84 if zigbee else 100)), 2, None, None),
        "NI": (b" ", 0, 0, 20),
        "AP": (b"\x00", 1, 0, 2),
        "BD": (b"\x03", 1, 0, 8),
        "D7": (b"\x01", 1, 0, 7),
        "D6": (b"\x00", 1, 0, 5),
        "CE": (b"\x00", 1, 0, 1),
        "SM": (b"\x00", 1, 0, 6),
        "DH": (b"\x00\x00\x00\x00", 4, 0, 0xFFFFFFFF),
        "DL": (b"\x00\x00\x00\x00" if zigbee else b"\x00\x00\x00\x00", 4, 0, 0xFFFFFFFF),
        "RO": (b"\x03", 1, 0, 0xFF),
        "EE": (b"\x00", 1, 0, 1),
        "GT": (b"\x03\xe8", 2, 2, 0x0CE4),
    }
    if zigbee:
        d.update({
            "ID": (bytes(8), 8, 0, (1 << 64) - 1),  # 64-bit PAN ID (0: the coordinator picks one)
            "SC": (b"\x7f\xff", 2, 1, 0xFFFF),
            "CH": (b"\x0c", 1, None, None),  # operating channel (read only on ZigBee)
            "MY": (b"\xff\xfe", 2, None, None),  # network address: not joined
            "JV": (b"\x00", 1, 0, 1),
            "AO": (b"\x00", 1, 0, 3),
        })
    else:
        d.update({
            "ID": (b"\x33\x32", 2, 0, 0xFFFF),
            "CH": (b"\x0c", 1, 0x0B, 0x1A),
            "MY": (b"\x00\x00", 2, 0, 0xFFFF),
            "MM": (b"\x00", 1, 0, 3),
        })
    return d


class SimXbeeModule:
    def __init__(self, firmware: str = "zigbee", ap: int = 0, bd: int = 3, serial_low: int = 0x41B2C3D4,
                 **params: int | bytes):
        if firmware not in ("zigbee", "802.15.4"):
            raise ValueError(f"firmware must be zigbee or 802.15.4, got {firmware!r}")
        self.firmware = firmware
        self._spec = _defaults(firmware, serial_low)
        self.values = {k: v[0] for k, v in self._spec.items()}
        self.values["AP"] = bytes((ap,))
        self.values["BD"] = bytes((bd,))
        for k, v in params.items():
            self.values[k] = v if isinstance(v, bytes) else self._encode(k, int(v))
        self.saved = dict(self.values)
        self.pending: dict[str, bytes] = {}
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)
        self._buf = bytearray()
        self._stop = threading.Event()
        self._thread = None
        self._cmd_mode = False
        self._last_rx = time.monotonic()
        self._plus = 0  # "+" characters of an escape sequence after a guard time
        self._plus_t = 0.0
        self._apply_later = False  # an 0x08 write: apply after its response
        self.frames = 0  # API frames answered
        self.garbage = 0  # bytes received at a wrong baud rate

    # ------------------------------------------------------------ values
    def _encode(self, name: str, v: int) -> bytes:
        width = self._spec[name][1]
        return v.to_bytes(max(width, 1), "big")

    def value(self, name: str) -> int | bytes:
        v = self.values[name]
        return v if self._spec[name][1] == 0 else int.from_bytes(v, "big")

    @property
    def ap(self) -> int:
        return self.values["AP"][0]

    @property
    def baud(self) -> int:
        return BD_BAUD[self.values["BD"][0]]

    def _check(self, name: str, param: bytes) -> bytes | None:
        """The value to store for a write of ``param`` to ``name``, or None if it is invalid."""
        value, width, lo, hi = self._spec[name]
        if lo is None:
            return None
        if width == 0:
            return param if lo <= len(param) <= hi else None
        if not param or len(param) > width:
            return None
        v = int.from_bytes(param, "big")
        return v.to_bytes(width, "big") if lo <= v <= hi else None

    def _apply(self) -> None:
        self.values.update(self.pending)
        self.pending.clear()

    def _command(self, name: str, param: bytes, queue: bool) -> tuple[int, bytes]:
        """(status, response data) of one AT command."""
        if name == "WR":
            self.saved = dict(self.values)
            return STATUS_OK, b""
        if name == "AC":
            self._apply_later = True  # after the response, as for an 0x08 write
            return STATUS_OK, b""
        if name == "RE":
            self.values = {k: v[0] for k, v in self._spec.items()}
            return STATUS_OK, b""
        if name == "FR":
            return STATUS_OK, b""
        if name not in self._spec:
            return STATUS_INVALID_COMMAND, b""
        if not param:
            return STATUS_OK, self.pending.get(name, self.values[name])
        v = self._check(name, param)
        if v is None:
            return STATUS_INVALID_PARAMETER, b""
        self.pending[name] = v
        if not queue:
            self._apply_later = True
        return STATUS_OK, b""

    # ------------------------------------------------------------ serial line
    def _host_baud(self) -> int | None:
        try:
            return _TERMIOS_BAUD.get(termios.tcgetattr(self.slave)[5])
        except termios.error:
            return None

    def _send(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            try:
                n = os.write(self.master, view)
                view = view[n:]
            except BlockingIOError:
                select.select([], [self.master], [], 0.05)

    def _handle_api(self) -> None:
        escaped = self.ap == 2
        while True:
            i = self._buf.find(b"\x7e")
            if i < 0:
                self._buf.clear()
                return
            del self._buf[:i]
            r = split_api_frame(self._buf, escaped)
            if r is None:
                return
            used, data = r
            del self._buf[:used]
            if data is None or data[0] not in (0x08, 0x09) or len(data) < 4:
                continue
            fid, name, param = data[1], data[2:4].decode("ascii", "replace").upper(), data[4:]
            self._apply_later = False
            status, value = self._command(name, param, queue=data[0] == 0x09)
            self.frames += 1
            if fid:
                # the answer leaves after the request's and its own character times at the baud
                # rate, plus ~1 ms of processing (a pty moves bytes at once)
                time.sleep(0.001 + (used + 9 + len(value)) * 10.0 / self.baud)
                self._send(xbee.api_frame(bytes((0x88, fid)) + data[2:4] + bytes((status,)) + value, escaped))
            if self._apply_later:
                self._apply()  # after the response: a new BD or AP holds from the next byte on

    def _handle_transparent(self, data: bytes, now: float) -> None:
        gt = int.from_bytes(self.values["GT"], "big") * 1e-3
        if not self._cmd_mode:
            for b in data:
                if b == ord("+") and (self._plus or now - self._last_rx >= gt * 0.9):
                    self._plus += 1
                    self._plus_t = now
                else:
                    self._plus = 0
            return
        self._buf += data
        while b"\r" in self._buf:
            line, _, rest = bytes(self._buf).partition(b"\r")
            self._buf = bytearray(rest)
            self._at_line(line.strip())

    def _at_line(self, line: bytes) -> None:
        text = line.decode("ascii", "replace").upper()
        if not text.startswith("AT"):
            self._send(b"ERROR\r")
            return
        for part in text[2:].split(","):
            name, arg = part[:2], part[2:].strip()
            if name == "CN":
                self._apply()
                self._cmd_mode = False
                self._send(b"OK\r")
                return
            if not arg:
                if name in ("WR", "AC", "RE"):
                    self._command(name, b"", False)
                    self._send(b"OK\r")
                elif name in self._spec:
                    v = self.pending.get(name, self.values[name])
                    self._send((v.decode() if self._spec[name][1] == 0 else f"{int.from_bytes(v, 'big'):X}").encode()
                               + b"\r")
                else:
                    self._send(b"ERROR\r")
                continue
            param = arg.encode() if name in self._spec and self._spec[name][1] == 0 else \
                int(arg, 16).to_bytes(8, "big").lstrip(b"\x00") or b"\x00"
            status, _ = self._command(name, param, queue=True)
            self._send(b"OK\r" if status == STATUS_OK else b"ERROR\r")

    def _serve(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            if self._plus >= 3 and now - self._plus_t >= int.from_bytes(self.values["GT"], "big") * 1e-3:
                self._plus = 0
                self._cmd_mode = True
                self._buf.clear()
                self._send(b"OK\r")
            r, _, _ = select.select([self.master], [], [], 0.02)
            if not r:
                continue
            try:
                data = os.read(self.master, 4096)
            except OSError:
                return
            if self._host_baud() != self.baud:
                self.garbage += len(data)
                self._last_rx = now
                self._plus = 0
                continue
            if self.ap == 0 or self._cmd_mode:
                self._handle_transparent(data, now)
            else:
                self._buf += data
                self._handle_api()
            self._last_rx = now

    def start(self) -> "SimXbeeModule":
        self._thread = threading.Thread(target=self._serve, name="sim-xbee", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()
