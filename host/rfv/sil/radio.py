"""The simulated XBee Pro S2C pair between the board's radio UART and the laptop's serial port.

Board side (what the firmware's radio UART talks to):

* firmware ``xbee_mode`` TRANSPARENT: the board XBee packetises the UART byte stream into RF
  packets (a packet ends when ``rf_packet_max`` bytes are buffered, 84 bytes = the S2C's
  unicast payload limit NP without encryption, or when the UART stays idle for the packetisation
  timeout RO, 3 character times, which between 2 ms telemetry bursts it always does; with
  ``split_probability`` > 0 a burst is also cut at random byte boundaries, seeded, as a busy
  radio or an MCU interrupt gap inside a frame would do).
* firmware ``xbee_mode`` API: the firmware writes 0x10 transmit requests; each request's RF data
  is one RF packet (parsed by :class:`TransmitRequestParser`, the simulated radio's own parser:
  ``rfv.protocol.xbee`` is the laptop's side and reads only receive frames). A request with a
  non-zero frame id is answered with a 0x8B transmit status (delivered) on the board UART.

Laptop side (what appears on the pseudo-terminal): ``laptop_api`` False: the RF payload bytes
as they are; True (API mode 1): every RF packet wrapped in one 0x90 Zigbee receive frame
(``rfv.protocol.xbee.receive_packet``), so a protocol frame split across RF packets is split
across 0x90 frames too.

Host -> board: bytes the host writes to the port are, with ``laptop_api``, 0x10 transmit
requests (their RF data is sent), else plain bytes; on the board side they reach the
firmware's radio RX as plain bytes (transparent) or as 0x90 receive frames (API mode).

Air (``profile``): ``"ideal"`` (the default of this class) delivers every UART burst at once, as
described above. Any other profile of rfv.sil.air (``802.15.4``, ``zigbee``, ...) puts the board
XBee's serial receive buffer, CTS, packetiser and radio channel (rfv.sil.air.BoardModule)
between the board UART and the laptop: a packet reaches the laptop when its air time ends, the
board may send only ``cts_room()`` bytes per period while it honours CTS, and 0x8B transmit
statuses report delivered/failed.

Link faults (host direction, applied to the RF payload bytes before the laptop XBee):
``loss_windows`` drop every byte in a time window, ``byte_loss_probability`` drops single bytes,
``corrupt_probability`` flips one bit of a byte. (Over the air the 802.15.4 FCS would drop a
corrupted packet; bytes lost or corrupted after the laptop radio, on a USB-serial adapter, are
what these model.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rfv.protocol import generated as g
from rfv.protocol import xbee
from rfv.sil import air

RF_PACKET_MAX = g.LINK["zigbee_max_rf_payload"]  # transparent packetisation (NP) [bytes]
BOARD_SRC64 = 0x0013A20041B2C3D4  # simulated board XBee's 64-bit address
LAPTOP_SRC64 = 0x0013A20040A1B2C3


@dataclass
class LinkFaults:
    loss_windows: list[tuple[float, float]] = field(default_factory=list)
    byte_loss_probability: float = 0.0
    corrupt_probability: float = 0.0

    def lost_at(self, t: float) -> bool:
        return any(a <= t < b for a, b in self.loss_windows)


TX_RF_OFFSET = air.TX_RF_OFFSET  # type, frame id, dest64 (8), dest16 (2), radius, options


class TransmitRequestParser:
    """Byte stream -> complete, checksum-valid 0x10 transmit requests (API mode 1, or API mode 2
    with ``escaped``)."""

    def __init__(self, escaped: bool = False):
        self._buf = bytearray()
        self.escaped = escaped
        self.bad = 0

    def feed(self, data: bytes) -> list[tuple[int, bytes]]:
        """Returns (frame id, RF data) per complete request; other frame types are skipped."""
        buf, out = self._buf, []
        buf += data
        while True:
            start = buf.find(b"\x7e")
            if start < 0:
                buf.clear()
                return out
            del buf[:start]
            r = air.split_api_frame(buf, self.escaped)
            if r is None:
                return out
            used, body = r
            if body is None:
                self.bad += 1
                del buf[:1]
                continue
            del buf[:used]
            if body[0] == xbee.TRANSMIT_REQUEST and len(body) >= TX_RF_OFFSET:
                out.append((body[1], body[TX_RF_OFFSET:]))


def transmit_status(frame_id: int, escaped: bool = False) -> bytes:
    """0x8B transmit status: delivered, no retries, no discovery."""
    return air.transmit_status(frame_id, escaped=escaped)


class XbeePair:
    def __init__(self, firmware_api: bool = False, laptop_api: bool = False, seed: int = 0,
                 rf_packet_max: int = RF_PACKET_MAX, split_probability: float = 0.0,
                 faults: LinkFaults | None = None, profile: str = air.IDEAL, escaped: bool = False,
                 uart_bytes_per_period: float = 46.08):
        self.firmware_api = firmware_api
        self.escaped = escaped  # firmware side in API mode 2 (AP=2)
        self.profile = profile
        self.module = None
        self.laptop_api = laptop_api
        self.rf_packet_max = rf_packet_max
        self.split_probability = split_probability
        self.faults = faults or LinkFaults()
        self.rng = np.random.default_rng(seed + 0x5EED)
        self._fw_parser = TransmitRequestParser(escaped)
        self._host_parser = TransmitRequestParser()
        self._status_to_board = bytearray()  # 0x8B answers for the firmware
        f = self.faults
        self._plain = not (firmware_api or laptop_api or split_probability > 0.0 or f.loss_windows
                           or f.byte_loss_probability > 0.0 or f.corrupt_probability > 0.0)
        self.rf_packets = 0
        self.bytes_lost = 0
        self.bytes_corrupted = 0
        if profile != air.IDEAL:
            self.module = air.BoardModule(air.profile(profile), api=firmware_api, escaped=escaped, seed=seed,
                                          faults=self.faults, uart_bytes_per_period=uart_bytes_per_period)
            self._plain = False

    def cts_room(self) -> int | None:
        """Bytes the board UART may send now before the board XBee de-asserts CTS (None: the
        ideal radio has no flow control)."""
        return None if self.module is None else self.module.room()

    # ---------------------------------------------------------------- board -> laptop
    def _rf_packets_from_uart(self, data: bytes) -> list[bytes]:
        if self.firmware_api:
            out = []
            for fid, rf in self._fw_parser.feed(data):
                if fid:
                    self._status_to_board += transmit_status(fid, self.escaped)
                out.append(rf)
            return out
        cuts = list(range(self.rf_packet_max, len(data), self.rf_packet_max))
        if self.split_probability > 0.0:
            extra = np.flatnonzero(self.rng.random(max(len(data) - 1, 0)) < self.split_probability) + 1
            cuts = sorted(set(cuts) | set(extra.tolist()))
        bounds = [0] + cuts + [len(data)]  # the last packet ends at the RO timeout after the burst
        return [data[a:b] for a, b in zip(bounds[:-1], bounds[1:])]

    def _damage(self, pkt: bytes, t: float) -> bytes:
        if self.faults.lost_at(t):
            self.bytes_lost += len(pkt)
            return b""
        if self.faults.byte_loss_probability <= 0.0 and self.faults.corrupt_probability <= 0.0:
            return pkt
        out = bytearray()
        for b in pkt:
            if self.rng.random() < self.faults.byte_loss_probability:
                self.bytes_lost += 1
                continue
            if self.rng.random() < self.faults.corrupt_probability:
                b ^= 1 << int(self.rng.integers(0, 8))
                self.bytes_corrupted += 1
            out.append(b)
        return bytes(out)

    @property
    def has_status(self) -> bool:
        """A 0x8B transmit status is waiting for the firmware."""
        return bool(self._status_to_board) or (self.module is not None and self.module.has_status)

    def board_to_laptop(self, uart_bytes: bytes, t: float) -> bytes:
        """Bytes the firmware wrote to its radio UART at time t -> bytes on the laptop's port."""
        if self.module is not None:
            self.module.accept(uart_bytes, t)
            return self._deliver(self.module.advance(t))
        if not uart_bytes:
            return b""
        if self._plain and len(uart_bytes) <= self.rf_packet_max:
            self.rf_packets += 1  # one RF packet, delivered as it is
            return uart_bytes
        out = bytearray()
        for pkt in self._rf_packets_from_uart(uart_bytes):
            self.rf_packets += 1
            pkt = self._damage(pkt, t)
            if not pkt:
                continue
            out += xbee.receive_packet(pkt, src64=BOARD_SRC64) if self.laptop_api else pkt
        return bytes(out)

    def _deliver(self, packets) -> bytes:
        return self.deliver_rf([p.rf for p in packets], [p.start for p in packets])

    def deliver_rf(self, rfs: list[bytes], starts: list[float]) -> bytes:
        """Port bytes of the RF packets ``rfs`` the board XBee sent (started at board times
        ``starts``), in order: through the link faults, wrapped in 0x90 frames for a laptop XBee
        in API mode."""
        self.rf_packets += len(rfs)
        f = self.faults
        if f.loss_windows or f.byte_loss_probability > 0.0 or f.corrupt_probability > 0.0:
            rfs = [self._damage(rf, start) for rf, start in zip(rfs, starts)]
        rfs = [rf for rf in rfs if rf]
        return xbee.receive_packets(rfs, src64=BOARD_SRC64) if self.laptop_api else b"".join(rfs)

    def flush_module(self, t: float) -> bytes:
        """Port bytes of everything the board XBee still holds after board time ``t``."""
        return b"" if self.module is None else self._deliver(self.module.flush(t))

    # ---------------------------------------------------------------- laptop -> board
    def laptop_to_board(self, port_bytes: bytes) -> bytes:
        """Bytes the host wrote to its port -> bytes on the firmware's radio UART."""
        status = bytes(self._status_to_board)
        self._status_to_board.clear()
        if self.module is not None:
            status += self.module.take_statuses()
        if not port_bytes:
            return status
        if self.laptop_api:
            packets = [rf for _, rf in self._host_parser.feed(port_bytes)]
        else:
            packets = [port_bytes]
        if not self.firmware_api:
            return b"".join(packets)
        return status + b"".join(xbee.receive_packet(p, src64=LAPTOP_SRC64, escaped=self.escaped)
                                for p in packets)
