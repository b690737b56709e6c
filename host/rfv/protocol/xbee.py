"""XBee API frames: 0x10 transmit requests, 0x90/0x80/0x81 receive frames, API mode 2 escaping.

API frame: 0x7E, length (big-endian, bytes of frame data), frame data (frame type first),
checksum 0xFF - (sum of frame data & 0xFF). In API mode 2 (AP=2) every byte after the 0x7E
that is 0x7E, 0x7D, 0x11 or 0x13 is sent as 0x7D followed by the byte XOR 0x20 (length and
checksum included; the checksum is over the unescaped data).

Frames carrying RF data (after the type byte, in the unescaped frame data):
    0x90 Zigbee receive packet: src64 (8), src16 (2), options (1), RF data
    0x80 802.15.4 receive, 64-bit source: src64 (8), RSSI (1), options (1), RF data
    0x81 802.15.4 receive, 16-bit source: src16 (2), RSSI (1), options (1), RF data
    0x10 transmit request (what the board writes to its XBee): frame id (1), dest64 (8),
         dest16 (2), radius (1), options (1), RF data
"""

from __future__ import annotations

from dataclasses import dataclass

from rfv.protocol import generated as g

START = 0x7E
ESCAPE = 0x7D
XON = 0x11
XOFF = 0x13
ESCAPED_BYTES = frozenset((START, ESCAPE, XON, XOFF))

TRANSMIT_REQUEST = 0x10
RX_ZIGBEE = 0x90
RX_64 = 0x80
RX_16 = 0x81
# frame type -> offset of the RF data in the frame data (type byte at 0). 0x10 is included so
# that the board's own UART output in API mode (transmit requests: frame id, dest64, dest16,
# radius, options, RF data) decodes too, e.g. from the simulated board or a UART tap.
RF_DATA_OFFSET = {RX_ZIGBEE: 12, RX_64: 11, RX_16: 5, TRANSMIT_REQUEST: 14}
RECEIVE_TYPES = frozenset(RF_DATA_OFFSET)
# API frame types a laptop's XBee may emit (receive, status, responses): accepted and skipped
KNOWN_TYPES = frozenset({RX_ZIGBEE, RX_64, RX_16, TRANSMIT_REQUEST, 0x88, 0x89, 0x8A, 0x8B, 0x8D, 0x8E, 0x91, 0x92,
                         0x95, 0x97, 0xA1, 0xA2, 0xA3, 0xA5})
# Largest frame-data length accepted (a 0x90 with 255 bytes of RF data has 267)
MAX_FRAME_DATA = 300
TX_OVERHEAD = g.LINK["api_tx_overhead"]  # 0x7E, length (2), type, frame id, dest64 (8), dest16 (2), radius, options, checksum


def checksum(frame_data: bytes) -> int:
    return 0xFF - (sum(frame_data) & 0xFF)


def escape(data: bytes) -> bytes:
    out = bytearray()
    for b in data:
        if b in ESCAPED_BYTES:
            out += bytes((ESCAPE, b ^ 0x20))
        else:
            out.append(b)
    return bytes(out)


def unescape(data: bytes) -> bytes:
    out = bytearray()
    it = iter(data)
    for b in it:
        if b == ESCAPE:
            nxt = next(it, None)
            if nxt is None:
                break
            out.append(nxt ^ 0x20)
        else:
            out.append(b)
    return bytes(out)


def api_frame(frame_data: bytes, escaped: bool = False) -> bytes:
    """A complete API frame around `frame_data` (type byte first)."""
    if not 1 <= len(frame_data) <= 0xFFFF:
        raise ValueError("API frame data must be 1..65535 bytes")
    body = len(frame_data).to_bytes(2, "big") + bytes(frame_data) + bytes((checksum(frame_data),))
    return bytes((START,)) + (escape(body) if escaped else body)


def transmit_request(rf: bytes, dest64: int = 0, dest16: int = 0xFFFE, frame_id: int = 0,
                     radius: int = 0, options: int = 0, escaped: bool = False) -> bytes:
    """API 0x10 transmit request carrying `rf` (several of our frames may be packed in it)."""
    data = (bytes((TRANSMIT_REQUEST, frame_id & 0xFF)) + dest64.to_bytes(8, "big")
            + dest16.to_bytes(2, "big") + bytes((radius & 0xFF, options & 0xFF)) + bytes(rf))
    return api_frame(data, escaped)


def receive_packet(rf: bytes, frame_type: int = RX_ZIGBEE, src64: int = 0x0013A20040A1B2C3,
                   src16: int = 0x1234, rssi: int = 0x28, options: int = 0x01,
                   escaped: bool = False) -> bytes:
    """An API receive frame (0x90, 0x80 or 0x81) carrying `rf`, as the laptop's XBee sends it."""
    if frame_type == RX_ZIGBEE:
        head = src64.to_bytes(8, "big") + src16.to_bytes(2, "big") + bytes((options,))
    elif frame_type == RX_64:
        head = src64.to_bytes(8, "big") + bytes((rssi, options))
    elif frame_type == RX_16:
        head = src16.to_bytes(2, "big") + bytes((rssi, options))
    else:
        raise ValueError(f"not a receive frame type: 0x{frame_type:02X}")
    return api_frame(bytes((frame_type,)) + head + bytes(rf), escaped)


def receive_packets(rfs, src64: int = 0x0013A20040A1B2C3, src16: int = 0x1234, options: int = 0x01) -> bytes:
    """``receive_packet(rf, RX_ZIGBEE, src64, src16, options=options)`` for each of ``rfs``,
    concatenated (API mode 1): the same bytes, with the fixed part of the frame made once."""
    head = bytes((RX_ZIGBEE,)) + src64.to_bytes(8, "big") + src16.to_bytes(2, "big") + bytes((options,))
    head_sum = sum(head)
    out = bytearray()
    for rf in rfs:
        n = len(head) + len(rf)
        if n > 0xFFFF:
            raise ValueError("API frame data must be 1..65535 bytes")
        out += bytes((START, n >> 8, n & 0xFF))
        out += head
        out += rf
        out.append(0xFF - ((head_sum + sum(rf)) & 0xFF))
    return bytes(out)


@dataclass(frozen=True)
class ApiFrame:
    frame_type: int
    data: bytes  # frame data, unescaped, type byte first
    offset: int  # input offset of the 0x7E
    end: int  # input offset just after the checksum
    escaped: bool  # True if it contained an escape and was read as API mode 2

    @property
    def rf_data(self) -> bytes | None:
        off = RF_DATA_OFFSET.get(self.frame_type)
        return None if off is None else self.data[off:]


NEED = "need"
BAD = "bad"


def _try_plain(buf, i: int):
    n = len(buf)
    if n - i < 4:
        return NEED
    length = (buf[i + 1] << 8) | buf[i + 2]
    if not 1 <= length <= MAX_FRAME_DATA or buf[i + 3] not in KNOWN_TYPES:
        return BAD
    end = i + 3 + length + 1
    if n < end:
        return NEED
    data = bytes(buf[i + 3:end - 1])
    if (sum(data) + buf[end - 1]) & 0xFF != 0xFF:
        return BAD
    return data, end, False


def _try_escaped(buf, i: int):
    """Reads an escaped frame starting at buf[i] == 0x7E; a raw 0x7E inside ends it as BAD."""
    n = len(buf)
    j = i + 1
    out = bytearray()
    target = None
    had_escape = False
    while True:
        if target is not None and len(out) == target:
            break
        if j >= n:
            return NEED
        b = buf[j]
        if b == START:
            return BAD
        if b == ESCAPE:
            if j + 1 >= n:
                return NEED
            b = buf[j + 1] ^ 0x20
            if buf[j + 1] == START:
                return BAD
            j += 2
            had_escape = True
        else:
            j += 1
        out.append(b)
        if target is None and len(out) == 3:
            length = (out[0] << 8) | out[1]
            if not 1 <= length <= MAX_FRAME_DATA or out[2] not in KNOWN_TYPES:
                return BAD
            target = 2 + length + 1
    data = bytes(out[2:-1])
    if (sum(data) + out[-1]) & 0xFF != 0xFF:
        return BAD
    return data, j, had_escape


class ApiFrameParser:
    """Incremental API frame parser for escaped (AP=2) and unescaped (AP=1) frames.

    With `escaped` None (automatic) it reads each frame both ways: without escape bytes both
    readings agree; otherwise the reading whose checksum holds is taken, and if both hold, the
    one followed by the next frame's 0x7E. (A wrong choice costs data, never a false frame of
    ours: every frame of ours inside is CRC-checked.) Bytes outside valid API frames are counted
    in `bytes_discarded`; `escapes_seen` counts frames read as escaped that contained escapes.
    """

    def __init__(self, escaped: bool | None = None):
        self.escaped = escaped  # None: decided frame by frame
        self._buf = bytearray()
        self._base = 0  # input offset of _buf[0]
        self.bytes_discarded = 0
        self.frames = 0
        self.escapes_seen = 0

    def _follows(self, end: int):
        """True if a 0x7E follows `end`, None if the buffer ends there, else False."""
        if end >= len(self._buf):
            return None
        return self._buf[end] == START

    def _attempt(self, i: int, final: bool):
        if self.escaped is True:
            return _try_escaped(self._buf, i)
        if self.escaped is False:
            return _try_plain(self._buf, i)
        rp = _try_plain(self._buf, i)
        re = _try_escaped(self._buf, i)
        if NEED in (rp, re):
            if not final and (rp is not BAD or re is not BAD):
                return NEED
            rp = BAD if rp is NEED else rp
            re = BAD if re is NEED else re
        if rp is BAD:
            return re
        if re is BAD:
            return rp
        if rp[:2] == re[:2]:
            return rp  # no escapes involved: the same frame
        # Both checksums hold (different data, or the same data with an escaped checksum
        # 0x7D read raw): take the reading followed by the next frame's 0x7E.
        fp, fe = self._follows(rp[1]), self._follows(re[1])
        if fe and not fp:
            return re
        if fp and not fe:
            return rp
        if not final and None in (fp, fe):
            return NEED
        return rp

    def feed(self, data: bytes, final: bool = False) -> list[ApiFrame]:
        buf = self._buf
        buf += data
        out: list[ApiFrame] = []
        pos = 0
        while True:
            i = buf.find(START, pos)
            if i < 0:
                self.bytes_discarded += len(buf) - pos
                pos = len(buf)
                break
            self.bytes_discarded += i - pos
            pos = i
            r = self._attempt(i, final)
            if r is NEED:
                if final:
                    pos = i + 1
                    self.bytes_discarded += 1
                    continue
                break
            if r is BAD:
                pos = i + 1
                self.bytes_discarded += 1
                continue
            fdata, end, had_escape = r
            out.append(ApiFrame(fdata[0], fdata, self._base + i, self._base + end, bool(had_escape)))
            self.escapes_seen += bool(had_escape)
            self.frames += 1
            pos = end
        del buf[:pos]
        self._base += pos
        return out

    def finish(self) -> list[ApiFrame]:
        return self.feed(b"", final=True)

    @property
    def pending(self) -> int:
        return len(self._buf)
