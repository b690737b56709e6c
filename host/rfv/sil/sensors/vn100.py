"""Simulated VectorNav VN-100 on its serial port 1 (paper Sec. 4; attitude contract in docs/conventions.md).

What the firmware sees, byte for byte:

* ASCII register commands ``$VNWRG,<reg>,<values>*XX`` / ``$VNRRG,<reg>*XX`` (XX = 8-bit XOR of
  the bytes between ``$`` and ``*``, uppercase hex; the literal ``XX`` skips the check as on the
  real sensor). A write is answered by the command echoed (``$VNWRG,<reg>,<values>*XX\\r\\n``,
  checksum recomputed), a read by ``$VNRRG,<reg>,<values>*XX``, an error by ``$VNERR,NN*XX``
  with the manual's codes (3 checksum, 4 command, 5/6 parameter count, 7 parameter, 8 register,
  9 read-only). ``$VNASY,0|1`` pauses/resumes async output, ``$VNWNV``/``$VNRFS``/``$VNRST`` are
  accepted (RFS/RST restore the power-on registers).
* Binary output packets of Binary Output Register 1..3 (registers 75..77): ``0xFA``, the group
  byte, one u16 field mask per active group (LE), the fields (LE), CRC-16-CCITT (XMODEM: poly
  0x1021, init 0) big-endian over everything after 0xFA. Only the common group (0x01) is
  simulated, with the fields TimeStartup (u64 ns), YawPitchRoll (3 f32 deg), Quaternion
  (4 f32, vector part first, scalar last, of C_NS), AngularRate (3 f32 rad/s); a request for
  any other group/field is answered with ``$VNERR,07``. Outputs are produced on the sensor's
  own 800 Hz clock (a seeded random phase against the board's clock) divided by RateDivisor.
* Power-on state: ASCII async output ``$VNYPR`` (register 6 = 1) at 40 Hz (register 7), binary
  outputs off, both serial ports at the power-on baud (115200 from the factory, FACTORY_BAUD, or
  what VNWNV saved); the board is wired to serial port 1 or 2 (``port``); register 30's serial
  checksum may be the 16-bit CRC (replies then end in ``*XXXX``). Register 5 without a port
  argument sets the port the command came in on; the reply leaves at the old baud, then the
  port switches. Binary output registers go to the ports of their AsyncMode (1, 2, 3 = both); a
  write whose output does not fit a target port's baud (10 bits a byte) is answered
  ``$VNERR,0C`` (12, insufficient baud rate). Error codes are sent in hex. While the board's UART
  runs at another baud (``line_baud``) the sensor understands nothing and the board receives
  what a UART at that baud makes of the line (:func:`uart_misread`). (The factory default is VNYMR; only VNYPR is simulated, which is as good a test
  of the firmware skipping ASCII lines. Documented simplification.)

Attitude from the truth (docs/conventions.md, inverse direction): C_NS = M^T C_IB T, yaw/pitch/roll the
3-2-1 angles of C_NS, omega^S = M^T omega_IB^B (:mod:`rfv.sil.sensors.frames`).

Noise (seeded ``numpy.random.Generator``), VN-100 datasheet levels (rugged/SMD, firmware 2.x):

* gyro angle random walk, noise density 0.0035 deg/s/sqrt(Hz): white noise per sample of
  1-sigma ``density * sqrt(800 Hz / 2)`` = 0.07 deg/s = 1.22e-3 rad/s;
* gyro in-run bias stability 10 deg/h: a constant bias per axis drawn from N(0, 10 deg/h)
  (4.8e-5 rad/s) unless ``gyro_bias`` is given;
* attitude: white noise of 1-sigma 0.05 deg per angle (the datasheet's angular resolution
  figure) on yaw, pitch, roll; a constant attitude bias (default zero: the datasheet's static
  accuracy, 0.5 deg pitch/roll and 2.0 deg magnetic heading, is available as
  ``Vn100Noise.datasheet_accuracy()`` for studies of its effect).

Faults (:class:`Vn100Faults`): CRC errors (one payload byte flipped in every packet inside a
time window, and/or with a probability), silence (no output, commands unanswered) in a time
window, and ignoring (no answer, no effect) or rejecting (``$VNERR,09``) every configuration
write.
"""

from __future__ import annotations

import binascii
import bisect
import math
import struct
from dataclasses import dataclass, field

import numpy as np

from rfv.sil.sensors.frames import DEFAULT_MOUNTING, c_ns_from_c_ib, check_rotation, euler321_from_matrix

BASE_RATE_HZ = 800.0
SYNC = 0xFA
DEG = math.pi / 180.0

# Common group (group 1) fields: bit -> (name, size in bytes). Sizes from the VN-100 manual.
COMMON_FIELD_SIZES = {0: 8, 1: 8, 2: 8, 3: 12, 4: 16, 5: 12, 6: 24, 7: 12, 8: 12, 9: 24,
                      10: 20, 11: 28, 12: 2, 13: 4, 14: 8}
SIMULATED_COMMON_FIELDS = {0: "TimeStartup", 3: "YawPitchRoll", 4: "Quaternion", 5: "AngularRate"}

ERR_CHECKSUM, ERR_COMMAND, ERR_TOO_FEW, ERR_TOO_MANY = 3, 4, 5, 6
ERR_PARAMETER, ERR_REGISTER, ERR_UNAUTHORIZED = 7, 8, 9
ERR_INSUFFICIENT_BAUD = 12  # sent as "VNERR,0C": the sensor writes its error codes in hex
FACTORY_BAUD = 115200
CHECKSUM_8BIT, CHECKSUM_CRC16 = 1, 3  # register 30 SerialChecksum

VALID_BAUDS = (9600, 19200, 38400, 57600, 115200, 128000, 230400, 460800, 921600)
VALID_ADOF = (1, 2, 4, 5, 10, 20, 25, 40, 50, 100, 200)
READ_ONLY = {1: "VN-100T-CR", 2: "8", 3: "0100012345", 4: "2.1.0.0"}


def nmea_checksum(body: bytes) -> int:
    """8-bit XOR of the bytes between ``$`` and ``*`` (VN-100 manual, 8-bit checksum)."""
    x = 0
    for b in body:
        x ^= b
    return x


def vn_crc(data: bytes) -> int:
    """CRC-16-CCITT of the VN binary protocol (poly 0x1021, init 0): XMODEM, i.e. crc_hqx."""
    return binascii.crc_hqx(data, 0)


def ascii_message(body: str, crc16: bool = False) -> bytes:
    """``$<body>*XX\\r\\n`` with the 8-bit checksum, or ``*XXXX`` with the CRC-16."""
    b = body.encode("ascii")
    if crc16:
        return b"$" + b + b"*%04X\r\n" % vn_crc(b)
    return b"$" + b + b"*%02X\r\n" % nmea_checksum(b)


def vnerr(code: int) -> str:
    """Body of an error reply; the code in hex as the sensor sends it (12 -> "VNERR,0C")."""
    return "VNERR,%02X" % code


def output_fits(packet_bytes: int, rate_divisor: int, baud: int) -> bool:
    """Binary output of packet_bytes at 800 / rate_divisor Hz fits the baud (10 bits a byte)."""
    return packet_bytes * 10 * BASE_RATE_HZ <= baud * rate_divisor


FIRMWARE_FIELDS = 0x0029  # TimeStartup | YawPitchRoll | AngularRate: the firmware's output (docs/firmware.md)
_FIRMWARE_PAYLOAD = struct.Struct("<BBHQ3f3f")  # sync, group, field mask, the three fields


def binary_packet(time_startup_ns: int, ypr_deg, rate_s) -> bytes:
    """One 38-byte packet of the firmware's configured output (common group, fields 0x0029) with
    the given values: TimeStartup [ns], yaw/pitch/roll [deg], angular rate in S [rad/s]; the
    same layout as :class:`Vn100Sim` sends (for tests that play the sensor sample by sample)."""
    body = _FIRMWARE_PAYLOAD.pack(SYNC, 0x01, FIRMWARE_FIELDS, int(time_startup_ns),
                                  *map(float, ypr_deg), *map(float, rate_s))
    return body + vn_crc(body[1:]).to_bytes(2, "big")


@dataclass(frozen=True)
class Vn100Noise:
    """Noise and bias levels [SI: rad, rad/s]. Defaults are the datasheet levels of the module doc."""

    gyro_noise_density: float = 0.0035 * DEG  # rad/s/sqrt(Hz)
    gyro_bias_sigma: float = 10.0 * DEG / 3600.0  # rad/s, in-run bias stability
    gyro_bias: tuple[float, float, float] | None = None  # rad/s in S; None: drawn from gyro_bias_sigma
    attitude_noise: tuple[float, float, float] = (0.05 * DEG, 0.05 * DEG, 0.05 * DEG)  # yaw, pitch, roll 1-sigma
    attitude_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)  # yaw, pitch, roll [rad]

    @staticmethod
    def none() -> "Vn100Noise":
        """A perfect sensor (for checking the frame algebra exactly)."""
        return Vn100Noise(gyro_noise_density=0.0, gyro_bias_sigma=0.0, gyro_bias=(0.0, 0.0, 0.0),
                          attitude_noise=(0.0, 0.0, 0.0))

    @staticmethod
    def datasheet_accuracy() -> "Vn100Noise":
        """Default noise plus the datasheet static accuracy as a fixed attitude bias."""
        return Vn100Noise(attitude_bias=(2.0 * DEG, 0.5 * DEG, 0.5 * DEG))

    def gyro_sigma(self, rate_hz: float = BASE_RATE_HZ) -> float:
        """White gyro noise 1-sigma per sample [rad/s] at the given output rate (bandwidth rate/2)."""
        return self.gyro_noise_density * math.sqrt(rate_hz / 2.0)


@dataclass
class Vn100Faults:
    """Fault injection; times in seconds of the board clock."""

    crc_error_windows: list[tuple[float, float]] = field(default_factory=list)
    crc_error_probability: float = 0.0
    silent_windows: list[tuple[float, float]] = field(default_factory=list)
    config: str = "normal"  # "normal" | "ignore" (no answer, no effect) | "reject" ($VNERR,09)

    def silent_at(self, t: float) -> bool:
        return any(a <= t < b for a, b in self.silent_windows)

    def crc_error_at(self, t: float) -> bool:
        return any(a <= t < b for a, b in self.crc_error_windows)


@dataclass(frozen=True)
class Vn100Setup:
    """How the sensor comes up and is wired (see the module doc)."""

    power_on_baud: int = FACTORY_BAUD  # both ports at power-on: a sensor from the factory
    port: int = 1  # the serial port wired to the board
    checksum: int = CHECKSUM_8BIT  # register 30 SerialChecksum at power-on

    @staticmethod
    def configured(baud: int) -> "Vn100Setup":
        """A sensor already set to ``baud`` and saved (VNWNV) by a previous setup."""
        return Vn100Setup(power_on_baud=baud)


@dataclass
class _BinaryOutput:
    async_mode: int = 0
    rate_divisor: int = 0
    group: int = 0
    fields: int = 0

    def active(self, port: int = 1) -> bool:
        """Output on serial port ``port`` (AsyncMode 1: port 1, 2: port 2, 3: both)."""
        return self.async_mode in (port, 3) and self.rate_divisor > 0 and self.group != 0

    def values(self) -> str:
        return f"{self.async_mode},{self.rate_divisor},{self.group:02X},{self.fields:04X}" if self.group \
            else f"{self.async_mode},{self.rate_divisor},0"


def uart_misread(data: bytes, t_end: float, tx_baud: float, rx_baud: float) -> list[tuple[float, bytes]]:
    """What a UART receiver at ``rx_baud`` (8N1, RM0410 USART: a start bit is a falling edge
    after the line was high, the bits are sampled at their middles, a byte with a low stop bit
    still reaches RDR with FE set) receives from ``data`` sent at ``tx_baud`` (8N1, LSB first,
    back to back, the last stop bit ending at ``t_end`` [s]; the line idles high before and
    after). A faster receiver gets at most one byte per falling edge of the line (about 2-3
    per byte of ASCII text), a slower one about one byte per 10 of its bit times. Returns
    (time [s] the chunk's last frame ended, bytes), one chunk per sent byte in which frames end."""
    bits = []
    for v in data:
        bits.append(0)
        bits.extend((v >> i) & 1 for i in range(8))
        bits.append(1)
    tb, rb = 1.0 / tx_baud, 1.0 / rx_baud
    t0 = t_end - len(bits) * tb
    n = len(bits)

    def level(t: float) -> int:
        i = int((t - t0) // tb)
        return bits[i] if 0 <= i < n else 1

    falls = [i for i in range(n) if bits[i] == 0 and (i == 0 or bits[i - 1] == 1)]
    out: list[tuple[float, bytes]] = []
    ready = t0
    slot, chunk, t_chunk = None, bytearray(), 0.0
    for i in falls:
        te = t0 + i * tb
        if te < ready:
            continue
        v = 0
        for k in range(8):
            v |= level(te + (k + 1.5) * rb) << k
        t_frame = te + 9.5 * rb  # the stop bit's sample: RXNE
        ready = t_frame
        s = min(int((t_frame - t0) // (10 * tb)), len(data) - 1) if t_frame < t_end else len(data)
        if s != slot and chunk:
            out.append((t_chunk, bytes(chunk)))
            chunk = bytearray()
        slot = s
        chunk.append(v)
        t_chunk = t_frame
    if chunk:
        out.append((t_chunk, bytes(chunk)))
    return out


class Vn100Sim:
    """The simulated sensor. Drive it with :meth:`receive` (bytes from the MCU) and :meth:`step`.

    ``step(t0, t1, truth)`` returns the list of ``(t_complete, bytes)`` the sensor sends in
    [t0, t1), each chunk stamped with the time its last byte has left the wire (latency plus
    10 bits per byte at the baud rate). ``truth(times) -> (C_IB (n,3,3), omega_IB^B (n,3))`` is
    evaluated, vectorised, at the sample instants.
    """

    def __init__(self, noise: Vn100Noise | None = None, mounting=DEFAULT_MOUNTING, seed: int = 0,
                 faults: Vn100Faults | None = None, baud: int = 921600, latency_s: float = 0.2e-3,
                 phase_s: float | None = None, port: int = 1, checksum: int = CHECKSUM_8BIT):
        """``baud``: power-on baud of both serial ports (FACTORY_BAUD for a sensor from the
        factory); ``port``: the serial port (1 or 2) wired to the board; ``checksum``: register
        30's SerialChecksum at power-on (CHECKSUM_CRC16: replies end in ``*XXXX``)."""
        if port not in (1, 2):
            raise ValueError("VN-100 serial port must be 1 or 2")
        self.noise = noise or Vn100Noise()
        self.mounting = check_rotation(mounting)
        self.faults = faults or Vn100Faults()
        self.rng = np.random.default_rng(seed)
        self.latency_s = latency_s
        self.power_on_baud = baud
        self.port = port
        self.power_on_checksum = checksum
        self.line_baud = baud  # the baud the board's UART runs at (set by the board)
        self.saved_baud: int | None = None  # register 5 of the wired port written to flash (VNWNV)
        self.phase_s = float(self.rng.uniform(0.0, 1.0 / BASE_RATE_HZ)) if phase_s is None else phase_s
        if self.noise.gyro_bias is None:
            self.gyro_bias = self.rng.normal(0.0, self.noise.gyro_bias_sigma, 3)
        else:
            self.gyro_bias = np.asarray(self.noise.gyro_bias, dtype=float)
        self._rx = bytearray()
        self._ready: list = []  # (ready time [s], bytes, sample time or None) not yet on the wire
        self._truth = None
        self._gen_end = 0.0
        self._windows: list = []  # the planned noise windows (plan), the first _win_i generated
        self._win_i = 0
        self._win_states: list = []
        self._on_wire: list[tuple[float, bytes]] = []  # (completion time, bytes) past the last step
        self._line_free = 0.0
        self.commands_received = 0
        self.commands: list[str] = []  # bodies (between $ and *) of the checksum-valid commands
        self.errors_sent = 0
        self.packets_sent = 0
        self.packets_corrupted = 0
        self._power_on()

    # ------------------------------------------------------------------ registers
    def _power_on(self) -> None:
        baud = self.power_on_baud if self.saved_baud is None else self.saved_baud
        self.port_baud = {1: baud, 2: baud}
        self.checksum = self.power_on_checksum
        self._baud_switch = None  # (time [s], port, baud) of a register 5 write not yet in effect
        self._new_baud = self._new_checksum = None
        self.ador = 1
        self.adof = 40
        self.async_paused = False
        self.binary = {75: _BinaryOutput(), 76: _BinaryOutput(), 77: _BinaryOutput()}

    @property
    def baud(self) -> int:
        """Baud of the wired serial port."""
        return self.port_baud[self.port]

    @property
    def line_ok(self) -> bool:
        """The board's UART runs at the wired port's baud (else both sides see garbage)."""
        return self.line_baud == self.baud

    def reset(self) -> None:
        """Power cycle: registers back to the power-on state, pending output dropped."""
        self._power_on()
        self._rx.clear()
        self._ready.clear()
        self._on_wire.clear()

    def _register_values(self, reg: int) -> str | None:
        if reg in READ_ONLY:
            return READ_ONLY[reg]
        if reg == 5:
            return str(self.baud)
        if reg == 30:
            return f"0,0,0,0,{self.checksum},0,1"
        if reg == 6:
            return str(self.ador)
        if reg == 7:
            return str(self.adof)
        if reg in self.binary:
            return self.binary[reg].values()
        return None

    def _write_register(self, reg: int, args: list[str]) -> int:
        """Apply a write; return 0 or a VN error code."""
        if reg in READ_ONLY:
            return ERR_UNAUTHORIZED
        try:
            if reg in (5, 6, 7):
                if len(args) < 1:
                    return ERR_TOO_FEW
                if len(args) > 1 + (reg == 5):  # baud accepts an optional serial port number
                    return ERR_TOO_MANY
                v = int(args[0])
                if reg == 5 and v not in VALID_BAUDS or reg == 6 and v not in (0, 1) \
                        or reg == 7 and v not in VALID_ADOF:
                    return ERR_PARAMETER
                if reg == 5:
                    port = int(args[1]) if len(args) > 1 else self.port  # default: the active port
                    if port not in (1, 2):
                        return ERR_PARAMETER
                    self._new_baud = (port, v)  # takes effect after the reply has been sent
                elif reg == 6:
                    self.ador = v
                else:
                    self.adof = v
                return 0
            if reg == 30:
                if len(args) != 7:
                    return ERR_TOO_FEW if len(args) < 7 else ERR_TOO_MANY
                if int(args[4]) not in (CHECKSUM_8BIT, CHECKSUM_CRC16):
                    return ERR_PARAMETER
                self._new_checksum = int(args[4])
                return 0
            if reg in self.binary:
                if len(args) < 3:
                    return ERR_TOO_FEW
                mode, div, group = int(args[0]), int(args[1]), int(args[2], 16)
                n_fields = bin(group).count("1")
                if len(args) < 3 + n_fields:
                    return ERR_TOO_FEW
                if len(args) > 3 + n_fields:
                    return ERR_TOO_MANY
                if not 0 <= mode <= 3 or not 0 <= div <= 65535 or group not in (0, 1):
                    return ERR_PARAMETER
                fields = int(args[3], 16) if n_fields else 0
                if group and (fields == 0 or fields & ~sum(1 << b for b in SIMULATED_COMMON_FIELDS)):
                    return ERR_PARAMETER
                out = _BinaryOutput(mode, div, group, fields)
                size = 4 + sum(COMMON_FIELD_SIZES[b] for b in range(16) if fields & (1 << b)) + 2
                for port in (1, 2):
                    if out.active(port) and not output_fits(size, div, self.port_baud[port]):
                        return ERR_INSUFFICIENT_BAUD
                self.binary[reg] = out
                return 0
        except ValueError:
            return ERR_PARAMETER
        return ERR_REGISTER

    # ------------------------------------------------------------------ commands
    def receive(self, data: bytes, t: float) -> None:
        """Bytes from the MCU arriving at board time ``t`` [s]. At a baud other than the wired
        port's the sensor sees framing errors only: nothing is understood."""
        if not self.line_ok:
            self._rx.clear()
            return
        self._rx += data
        while True:
            nl = self._rx.find(b"\n")
            if nl < 0:
                if len(self._rx) > 256:  # the sensor's 256-character input buffer
                    self._rx.clear()
                    self._reply(t, self._msg(vnerr(2)), error=True)
                return
            line = bytes(self._rx[:nl]).strip()
            del self._rx[: nl + 1]
            start = line.find(b"$")
            if start >= 0:
                self._command(line[start:], t)

    def _msg(self, body: str) -> bytes:
        return ascii_message(body, crc16=self.checksum == CHECKSUM_CRC16)

    def _reply(self, t: float, msg: bytes, error: bool = False) -> None:
        if self.faults.silent_at(t):
            return
        self.errors_sent += error
        self._ready.append((t + self.latency_s, msg, None))
        self._ready.sort(key=lambda c: c[0])

    def _command(self, line: bytes, t: float) -> None:
        self.commands_received += 1
        star = line.rfind(b"*")
        if star < 0:
            self._reply(t, self._msg(vnerr(ERR_CHECKSUM)), error=True)
            return
        body, check = line[1:star], line[star + 1:star + 3]
        if check.upper() != b"XX":
            try:
                ok = int(check, 16) == nmea_checksum(body)
            except ValueError:
                ok = False
            if not ok:
                self._reply(t, self._msg(vnerr(ERR_CHECKSUM)), error=True)
                return
        self.commands.append(body.decode("ascii", "replace"))
        parts = body.decode("ascii", "replace").split(",")
        cmd, args = parts[0], parts[1:]
        is_config = cmd in ("VNWRG", "VNWNV", "VNRFS", "VNASY")
        if is_config and self.faults.config == "ignore":
            return
        if is_config and self.faults.config == "reject":
            self._reply(t, self._msg(vnerr(ERR_UNAUTHORIZED)), error=True)
            return
        if cmd in ("VNWRG", "VNRRG"):
            if not args:
                self._reply(t, self._msg(vnerr(ERR_TOO_FEW)), error=True)
                return
            try:
                reg = int(args[0])
            except ValueError:
                self._reply(t, self._msg(vnerr(ERR_REGISTER)), error=True)
                return
            if cmd == "VNRRG":
                values = self._register_values(reg)
                if values is None:
                    self._reply(t, self._msg(vnerr(ERR_REGISTER)), error=True)
                elif len(args) > 1:
                    self._reply(t, self._msg(vnerr(ERR_TOO_MANY)), error=True)
                else:
                    self._reply(t, self._msg(f"VNRRG,{reg:02d},{values}"))
                return
            self._new_baud = self._new_checksum = None
            err = self._write_register(reg, args[1:])
            if err:
                self._reply(t, self._msg(vnerr(err)), error=True)
            else:
                reply = self._msg(body.decode("ascii"))
                self._reply(t, reply)
                if self._new_checksum is not None:
                    self.checksum = self._new_checksum
                if self._new_baud is not None:
                    # the reply leaves at the old baud; the port switches once it has
                    port, v = self._new_baud
                    self._baud_switch = (t + self.latency_s + len(reply) * 10.0 / self.port_baud[port], port, v)
                if reg in (6, 7) or reg in self.binary:
                    self._config_changed(t + self.latency_s)
            return
        if cmd == "VNASY":
            if len(args) != 1 or args[0] not in ("0", "1"):
                self._reply(t, self._msg(vnerr(ERR_PARAMETER)), error=True)
                return
            self.async_paused = args[0] == "0"
            self._reply(t, self._msg(body.decode("ascii")))
            self._config_changed(t + self.latency_s)
            return
        if cmd in ("VNWNV", "VNRFS", "VNRST"):
            self._reply(t, self._msg(cmd))
            if cmd == "VNWNV":
                self.saved_baud = self.baud
            elif cmd == "VNRFS":
                self.saved_baud = None
            if cmd != "VNWNV":
                self._power_on()
                self._config_changed(t + self.latency_s)
            return
        self._reply(t, self._msg(vnerr(ERR_COMMAND)), error=True)

    # ------------------------------------------------------------------ output
    def _base_indices(self, t0: float, t1: float) -> np.ndarray:
        """Indices k of the 800 Hz base samples at phase + k/800 in [t0, t1)."""
        k0 = math.ceil((t0 - self.phase_s) * BASE_RATE_HZ - 1e-9)
        k1 = math.ceil((t1 - self.phase_s) * BASE_RATE_HZ - 1e-9)
        return np.arange(max(k0, 0), max(k1, 0))

    def generate(self, t0: float, t1: float, truth) -> None:
        """Produce the asynchronous output (binary packets, ASCII YPR) of the samples in [t0, t1).

        ``truth`` must cover [t0, t1); it is kept so that a configuration change at t inside the
        window regenerates the output from t (:meth:`receive` does that). Output is sent by
        :meth:`deliver`.
        """
        self._truth, self._gen_end = truth, t1
        self._windows, self._win_i, self._win_states = [], 0, []
        self._generate(t0, t1)

    def plan(self, bounds, truth) -> None:
        """The next stretch of board time, ``bounds[0]`` to ``bounds[-1]`` [s], with ``truth``
        covering it, cut into the noise windows [bounds[i], bounds[i + 1]): :meth:`generate_to`
        produces its output a window at a time, each window's noise drawn as one
        :meth:`generate` call of that window draws it, so the output does not depend on how many
        windows are planned at once; :meth:`rewind` takes back the windows after an instant
        before the sensor receives bytes then (a command acts on the windows not begun, as it
        would on windows generated after it)."""
        self._truth = truth
        self._windows = list(zip(bounds[:-1], bounds[1:]))
        self._win_i = 0
        self._win_states: list = []  # the generator's state before each window generated

    def generate_to(self, t: float) -> None:
        """Generate the planned windows that begin before board time ``t`` [s]."""
        wins, i0 = self._windows, self._win_i
        i1 = i0
        while i1 < len(wins) and wins[i1][0] < t:
            i1 += 1
        if i1 == i0:
            return
        one = self._single_output()
        states = self._win_states
        if one is None:
            for t0, t1 in wins[i0:i1]:
                states.append(self._window_state())
                self._generate(t0, t1)
                self._gen_end = t1
        else:
            self._generate_binary_windows(one, wins[i0:i1], states)
            self._gen_end = wins[i1 - 1][1]
        self._win_i = i1

    def rewind(self, t: float) -> None:
        """Take back the generated windows beginning at or after ``t`` [s]: their output leaves
        the queue (it is not on the wire: it begins after t) and the noise generator returns to
        its state before them (and the packet counters to theirs); they are generated again by
        :meth:`generate_to`."""
        wins = self._windows
        i = self._win_i
        while i > 0 and wins[i - 1][0] >= t:
            i -= 1
        if i == self._win_i:
            return
        t_cut = wins[i][0]
        self._ready = [c for c in self._ready if c[2] is None or c[2] < t_cut]
        self.rng.bit_generator.state, self.packets_sent, self.packets_corrupted = self._win_states[i]
        del self._win_states[i:]
        self._win_i = i
        self._gen_end = t_cut

    def _window_state(self):
        """What generating a window changes besides the queue: the noise generator, the counters."""
        return self.rng.bit_generator.state, self.packets_sent, self.packets_corrupted

    def _single_output(self):
        """The one binary output active on the wired port when nothing else is (no ASCII output,
        no silence or CRC faults, not paused), else None."""
        f = self.faults
        if self.async_paused or self.ador == 1 or f.silent_windows or f.crc_error_windows or f.crc_error_probability > 0:
            return None
        active = [b for reg, b in self.binary.items() if b.active(self.port)]
        return active[0] if len(active) == 1 else None

    def _generate_binary_windows(self, b, wins, states) -> None:
        """:meth:`_generate` of each window for the one binary output ``b``, the samples of all
        windows measured at once: each window's noise is drawn as its own call draws it
        (attitude then rate, for its samples), the rest is elementwise, the same floats."""
        ks_all, noise_a, noise_g = [], [], []
        rng, sigma = self.rng, self.noise.gyro_sigma()
        for t0, t1 in wins:
            states.append(self._window_state())
            if t1 <= t0:
                continue
            k = self._base_indices(t0, t1)
            ks = k[k % b.rate_divisor == 0]
            if ks.size:
                n = ks.size
                noise_a.append(rng.normal(0.0, 1.0, (n, 3)))
                noise_g.append(rng.normal(0.0, sigma, (n, 3)))
                ks_all.append(ks)
        if ks_all:
            noise = np.concatenate(noise_a), np.concatenate(noise_g)
            self._ready.extend(self._binary_packets(np.concatenate(ks_all), b, self._truth, noise))
            self._ready.sort(key=lambda c: c[0])

    def _generate(self, t0: float, t1: float) -> None:
        if self.async_paused or t1 <= t0:
            return
        k = self._base_indices(t0, t1)
        if k.size == 0:
            return
        silent = self.faults.silent_windows
        for reg in (75, 76, 77):
            b = self.binary[reg]
            if not b.active(self.port):
                continue
            ks = k[k % b.rate_divisor == 0]
            if silent:
                ks = ks[[not self.faults.silent_at(self.phase_s + kk / BASE_RATE_HZ) for kk in ks]]
            if ks.size:
                self._ready.extend(self._binary_packets(ks, b, self._truth))
        if self.ador == 1:
            div = int(BASE_RATE_HZ // self.adof)
            ks = k[k % div == 0]
            if silent:
                ks = ks[[not self.faults.silent_at(self.phase_s + kk / BASE_RATE_HZ) for kk in ks]]
            if ks.size:
                self._ready.extend(self._ascii_ypr(ks, self._truth))
        self._ready.sort(key=lambda c: c[0])

    def _config_changed(self, t: float) -> None:
        """Output configuration changed at t: drop async output not yet begun and regenerate."""
        if self._truth is None:
            return
        self._ready = [c for c in self._ready if c[2] is None or c[2] < t]
        self._generate(t, self._gen_end)

    def deliver(self, t_end: float) -> list[tuple[float, bytes]]:
        """Chunks whose last byte has left the wire before t_end: list of (t_complete [s], bytes).

        One serial line: chunks go out in the order they are ready (event time plus latency),
        each starting when the previous one has left the wire (10 bits per byte); a chunk that
        has begun stays on the wire even if it completes after t_end.
        """
        ready = self._ready
        i = 0
        while i < len(ready) and ready[i][0] < t_end:
            start = max(ready[i][0], self._line_free)
            if start >= t_end:
                break
            self._line_free = start + len(ready[i][1]) * 10.0 / self.baud
            self._on_wire.append((self._line_free, ready[i][1]))
            i += 1
        if i:
            del ready[:i]
        switch = self._baud_switch
        if switch is not None and switch[0] <= t_end:
            self._baud_switch = None  # applied below, after what left the wire at the old baud
        else:
            switch = None
        if not self._on_wire or self._on_wire[0][0] >= t_end:
            if switch:
                self.port_baud[switch[1]] = switch[2]
            return []
        sent = [c for c in self._on_wire if c[0] < t_end]
        self._on_wire = self._on_wire[len(sent):]
        if not self.line_ok:
            # the board's UART samples at another baud: what its receiver makes of the line
            sent = [c for tc, b in sent for c in uart_misread(b, tc, self.baud, self.line_baud)]
        if switch:
            self.port_baud[switch[1]] = switch[2]
        return sent

    def can_deliver_many(self) -> bool:
        """:meth:`deliver_many` applies: the line is good and no baud change is pending (nothing
        but the MCU's commands, :meth:`receive`, changes either)."""
        return self._baud_switch is None and self.line_baud == self.baud

    def deliver_many(self, t_ends):
        """``[deliver(t) for t in t_ends]`` (increasing tick ends) while :meth:`can_deliver_many`
        holds and nothing is received in between, flattened: (tick index of each chunk (int
        array), completion time of each chunk [s] (list), its bytes (list)), chunks in order; the
        same chunks and the same state after. A chunk begins at max(ready, line free) and goes on
        the wire at the first tick end after its beginning, whatever the tick grid, so the line
        is run once over the window and each chunk given to the first tick that ends after its
        last byte."""
        ready, wire = self._ready, self._on_wire
        free, baud = self._line_free, self.baud
        t_last = t_ends[-1]
        i = 0
        for tr, data, _ in ready:
            if tr >= t_last:
                break
            start = tr if tr > free else free
            if start >= t_last:
                break
            free = start + len(data) * 10.0 / baud
            wire.append((free, data))
            i += 1
        if i:
            del ready[:i]
            self._line_free = free
        # the line is serial: completion times increase along the wire
        tcs = [c[0] for c in wire]
        used = bisect.bisect_left(tcs, t_last)
        tcs = tcs[:used]
        datas = [c[1] for c in wire[:used]]
        if used:
            del wire[:used]
        tick_of = np.searchsorted(np.asarray(t_ends, dtype=float), tcs, side="right")
        return tick_of, tcs, datas

    def delivery_state(self):
        """What :meth:`deliver` changes (for :meth:`restore_delivery`)."""
        return list(self._ready), list(self._on_wire), self._line_free

    def restore_delivery(self, state) -> None:
        ready, wire, self._line_free = state
        self._ready[:] = ready
        self._on_wire[:] = wire

    def step(self, t0: float, t1: float, truth) -> list[tuple[float, bytes]]:
        """generate(t0, t1, truth) then deliver(t1)."""
        self.generate(t0, t1, truth)
        return self.deliver(t1)

    def measure(self, times: np.ndarray, truth, noise=None):
        """Noisy sensor readings at ``times``: (yaw, pitch, roll) [rad] (n,3), omega^S [rad/s] (n,3).
        ``noise``: the (attitude, rate) draws of these samples, if already drawn (else drawn
        here: standard normal (n,3), then normal with the rate sigma (n,3))."""
        C_IB, omega_b = truth(times)
        C_NS = c_ns_from_c_ib(C_IB, self.mounting)
        yaw, pitch, roll = euler321_from_matrix(C_NS)
        ypr = np.stack([yaw, pitch, roll], -1)
        n = len(times)
        za = self.rng.normal(0.0, 1.0, (n, 3)) if noise is None else noise[0]
        ypr = ypr + np.asarray(self.noise.attitude_bias) + za * np.asarray(self.noise.attitude_noise)
        ypr[:, 0] = (ypr[:, 0] + math.pi) % (2 * math.pi) - math.pi  # yaw in [-180, 180) deg
        omega_s = np.asarray(omega_b, dtype=float) @ self.mounting  # omega^S = M^T omega^B
        zg = self.rng.normal(0.0, self.noise.gyro_sigma(), (n, 3)) if noise is None else noise[1]
        omega_s = omega_s + self.gyro_bias + zg
        return ypr, omega_s, C_NS

    def _binary_packets(self, ks: np.ndarray, b: _BinaryOutput, truth, noise=None) -> list[tuple[float, bytes]]:
        times = self.phase_s + ks / BASE_RATE_HZ
        ypr, omega_s, C_NS = self.measure(times, truth, noise)
        n = len(times)
        # the packets as one numpy structured array (fields in bit order, little-endian)
        dt = [("sync", "u1"), ("group", "u1"), ("mask", "<u2")]
        if b.fields & 0x01:
            dt.append(("time", "<u8"))
        if b.fields & 0x08:
            dt.append(("ypr", "<f4", (3,)))
        if b.fields & 0x10:
            dt.append(("quat", "<f4", (4,)))
        if b.fields & 0x20:
            dt.append(("rate", "<f4", (3,)))
        dt.append(("crc", ">u2"))
        arr = np.zeros(n, dtype=dt)
        arr["sync"], arr["group"], arr["mask"] = SYNC, 0x01, b.fields
        if b.fields & 0x01:
            arr["time"] = np.round(times * 1e9).astype(np.uint64)
        if b.fields & 0x08:
            arr["ypr"] = ypr / DEG
        if b.fields & 0x10:
            arr["quat"] = [_quaternion_vector_first(C) for C in C_NS]
        if b.fields & 0x20:
            arr["rate"] = omega_s
        raw = arr.tobytes()
        size = arr.dtype.itemsize
        crc_at, p_err = self.faults.crc_error_at, self.faults.crc_error_probability
        self.packets_sent += n
        if not self.faults.crc_error_windows and p_err <= 0.0:  # no faults: the same packets, one pass
            crc, mv = binascii.crc_hqx, memoryview(raw)
            arr["crc"] = [crc(mv[i * size + 1:(i + 1) * size - 2], 0) for i in range(n)]  # vn_crc, in C
            raw = arr.tobytes()
            pkts = [raw[i * size:(i + 1) * size] for i in range(n)]
            return list(zip((times + self.latency_s).tolist(), pkts, times.tolist()))
        out = []
        for i in range(n):
            t = float(times[i])
            pkt = raw[i * size:(i + 1) * size - 2]
            pkt += vn_crc(pkt[1:]).to_bytes(2, "big")
            if (self.faults.crc_error_windows and crc_at(t)) or (p_err > 0.0 and self.rng.random() < p_err):
                bad = bytearray(pkt)
                pos = 4 + int(self.rng.integers(0, size - 6))
                bad[pos] ^= 1 << int(self.rng.integers(0, 8))
                pkt = bytes(bad)
                self.packets_corrupted += 1
            out.append((t + self.latency_s, pkt, t))
        return out

    def _ascii_ypr(self, ks: np.ndarray, truth) -> list[tuple[float, bytes]]:
        times = self.phase_s + ks / BASE_RATE_HZ
        ypr, _, _ = self.measure(times, truth)
        out = []
        for t, (y, p, r) in zip(times, ypr / DEG):
            msg = self._msg(f"VNYPR,{y:+08.3f},{p:+08.3f},{r:+08.3f}")
            out.append((t + self.latency_s, msg, t))
        return out


def _quaternion_vector_first(C: np.ndarray) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of the passive matrix C (VectorNav order: vector part first)."""
    w = math.sqrt(max(0.0, 1.0 + C[0, 0] + C[1, 1] + C[2, 2])) / 2.0
    if w > 1e-6:
        return ((C[1, 2] - C[2, 1]) / (4 * w), (C[2, 0] - C[0, 2]) / (4 * w), (C[0, 1] - C[1, 0]) / (4 * w), w)
    x = math.sqrt(max(0.0, 1.0 + C[0, 0] - C[1, 1] - C[2, 2])) / 2.0
    return (x, (C[0, 1] + C[1, 0]) / (4 * x), (C[0, 2] + C[2, 0]) / (4 * x), (C[1, 2] - C[2, 1]) / (4 * x))


def parse_binary_packet(pkt: bytes) -> dict:
    """Decode one simulated packet (common group only) back to SI values; for tests and tools."""
    if pkt[0] != SYNC or pkt[1] != 0x01:
        raise ValueError("not a common-group VN-100 binary packet")
    if vn_crc(pkt[1:]) != 0:
        raise ValueError("VN-100 packet CRC mismatch")
    fields = struct.unpack_from("<H", pkt, 2)[0]
    off, out = 4, {}
    for bit in range(16):
        if not fields & (1 << bit):
            continue
        if bit == 0:
            out["time_startup"] = struct.unpack_from("<Q", pkt, off)[0] * 1e-9
        elif bit == 3:
            out["ypr"] = np.array(struct.unpack_from("<3f", pkt, off)) * DEG
        elif bit == 4:
            out["quaternion"] = np.array(struct.unpack_from("<4f", pkt, off))
        elif bit == 5:
            out["omega"] = np.array(struct.unpack_from("<3f", pkt, off))
        off += COMMON_FIELD_SIZES[bit]
    return out
