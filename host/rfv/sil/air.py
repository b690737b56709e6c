"""The air between the two XBee Pro S2C modules: per-packet air time of each radio profile, the
board module's serial receive buffer with CTS flow control, its packetiser and its 0x8B
transmit status. Used by rfv.sil.radio.XbeePair for every profile except ``ideal``.

Profiles (docs/sil.md, "Radio profiles", has the arithmetic and the sources):

* ``802.15.4`` (S2C 802.15.4 firmware, MM=2: 802.15.4 MAC with ACKs, no Digi header) and
  ``802.15.4-noack`` (MM=1, or transmit option 0x01 on a request): air time from the PHY
  (IEEE 802.15.4-2006 2.4 GHz O-QPSK, 250 kb/s = 32 us per byte, 16 us per symbol):
  unslotted CSMA-CA (one random backoff of 0..2^macMinBE - 1 = 0..7 unit backoff periods of
  320 us, then CCA 8 symbols = 128 us and the RX-to-TX turnaround 12 symbols = 192 us), the
  frame (SHR 5 B + PHR 1 B + MAC header 21 B with 64-bit addresses and PAN ID compression +
  FCS 2 B + RF data), with ACKs the turnaround 192 us and the 11-byte ACK frame (352 us), then
  the long inter-frame spacing LIFS 40 symbols = 640 us (SIFS 192 us for frames <= 18 B).
  At most 100 bytes of RF data per packet (the S2C 802.15.4 guide, NP).
* ``zigbee`` variants: Digi's measured application throughput (XBee/XBee-PRO ZigBee RF Modules
  User Guide, "Throughput": 100,000 bytes at 115200 baud, no route discoveries): 35 kb/s one hop
  router to router without security (``zigbee``), 25 kb/s router to end device (``zigbee-ed``),
  21 kb/s end device to router (``zigbee-ed-router``), 10 kb/s over 4 hops (``zigbee-4hop``).
  Digi measured with full packets, so every packet costs the time of a full 84-byte unicast
  payload (NP without APS encryption) at that rate: the per-packet cost of ZigBee (NWK/APS
  headers, MAC and APS acknowledgements) does not shrink with a short payload.

Serial receive buffer (both guides, "Flow control"): 174 bytes (the figure of the S2C 802.15.4
guide; the ZigBee guide gives no size and the same module hardware is assumed); with D7=1 the
module de-asserts CTS when the buffer is 17 bytes from full (157 bytes in it) and re-asserts it
when 34 bytes are free. A sender that ignores CTS loses the bytes that do not fit (counted in
``bytes_dropped``); the module then finds a broken API frame and skips it.

Packets: in API mode a complete, checksum-valid 0x10 transmit request (AP=1, or AP=2 with
escapes) is one RF packet; a request with more RF data than NP is refused (status 0x74). In
transparent mode the buffer is cut into packets of NP bytes, and the rest goes out when the
UART idles for the packetisation timeout RO (3 character times, 130 us at 230400 baud) -- here:
in any period in which the board's UART did not send its full per-period capacity.

Transmit status (API mode, frame id != 0): 0x8B with delivery status 0x00 (delivered) when the
packet's air time ends; inside a ``LinkFaults.loss_windows`` window an acknowledged profile
reports a failure (0x01 MAC ACK failure for 802.15.4 after its retries, 0x21 network ACK failure
for ZigBee), an unacknowledged one cannot know and reports 0x00.

Everything is seeded and evaluated in board time: the simulated board calls ``accept`` with the
bytes its UART sent in a period and ``advance`` at the period's end.
"""

from __future__ import annotations

import ctypes
import functools
from dataclasses import dataclass

import numpy as np

from rfv.protocol import xbee

US = 1e-6
BYTE_S = 32 * US  # 802.15.4 2.4 GHz O-QPSK: 250 kb/s
SYMBOL_S = 16 * US
UNIT_BACKOFF_S = 20 * SYMBOL_S  # aUnitBackoffPeriod, 320 us
CCA_S = 8 * SYMBOL_S  # 128 us
TURNAROUND_S = 12 * SYMBOL_S  # aTurnaroundTime, 192 us
LIFS_S = 40 * SYMBOL_S  # 640 us
SIFS_S = 12 * SYMBOL_S  # 192 us
MAX_SIFS_FRAME = 18  # aMaxSIFSFrameSize (MPDU bytes)
MAC_MIN_BE = 3
SHR_PHR = 6  # preamble 4, SFD 1, PHR 1
MAC_OVERHEAD = 23  # frame control 2, seq 1, dest PAN 2, dest 64-bit 8, src 64-bit 8, FCS 2
ACK_FRAME = SHR_PHR + 5  # frame control 2, seq 1, FCS 2
MAC_RETRIES = 3  # macMaxFrameRetries: a failed acknowledged packet is sent 1 + 3 times

SERIAL_BUFFER = 174
CTS_MARGIN = 17  # CTS de-asserted when the buffer is this many bytes from full
CTS_REASSERT_FREE = 34

STATUS_OK = 0x00
STATUS_MAC_ACK_FAILURE = 0x01
STATUS_NETWORK_ACK_FAILURE = 0x21
STATUS_PAYLOAD_TOO_LARGE = 0x74
TX_OPTION_DISABLE_ACK = 0x01


@dataclass(frozen=True)
class AirProfile:
    name: str
    doc: str
    max_rf_payload: int  # NP [bytes of RF data per packet]
    kind: str  # "phy" (802.15.4 arithmetic) or "measured" (Digi's ZigBee throughput)
    acks: bool = True  # acknowledged unicast (802.15.4 MM=2, ZigBee always)
    measured_bps: float = 0.0  # "measured": Digi's application throughput [bit/s]

    def air_time(self, rf_len: int, backoff_units: float, ack: bool | None = None) -> float:
        """Channel time [s] of one packet with ``rf_len`` bytes of RF data; ``backoff_units``
        is the CSMA-CA backoff in unit backoff periods (802.15.4), ``ack`` overrides the
        profile's acknowledgement (transmit option 0x01)."""
        if self.kind == "measured":
            return self.max_rf_payload * 8.0 / self.measured_bps
        ack = self.acks if ack is None else ack
        mpdu = MAC_OVERHEAD + rf_len
        t = backoff_units * UNIT_BACKOFF_S + CCA_S + TURNAROUND_S + (SHR_PHR + mpdu) * BYTE_S
        if ack:
            t += TURNAROUND_S + ACK_FRAME * BYTE_S
        return t + (LIFS_S if mpdu > MAX_SIFS_FRAME else SIFS_S)

    def air_bytes(self, rf_len: int, ack: bool | None = None) -> int:
        """Bytes radiated for one packet (802.15.4: PHY + MAC + RF data (+ ACK frame));
        ``measured`` profiles: the bytes the same air time carries at 250 kb/s."""
        if self.kind == "measured":
            return int(round(self.air_time(rf_len, 0) / BYTE_S))
        ack = self.acks if ack is None else ack
        return SHR_PHR + MAC_OVERHEAD + rf_len + (ACK_FRAME if ack else 0)

    @property
    def mean_backoff_units(self) -> float:
        return ((1 << MAC_MIN_BE) - 1) / 2.0

    @property
    def throughput_bps(self) -> float:
        """What the profile carries [bit/s of RF data]: full packets back to back (802.15.4:
        at the mean backoff)."""
        return self.max_rf_payload * 8.0 / self.air_time(self.max_rf_payload, self.mean_backoff_units)


PROFILES: dict[str, AirProfile] = {p.name: p for p in (
    AirProfile("802.15.4", "S2C 802.15.4 firmware, MM=2 (802.15.4 MAC, ACKs), air time from the PHY", 100, "phy", True),
    AirProfile("802.15.4-noack", "S2C 802.15.4 firmware, MM=1 (no MAC ACKs)", 100, "phy", False),
    AirProfile("zigbee", "ZigBee, 1 hop router to router, no security: Digi's measured 35 kb/s", 84, "measured",
               True, 35000.0),
    AirProfile("zigbee-ed", "ZigBee, router to end device: Digi's measured 25 kb/s", 84, "measured", True, 25000.0),
    AirProfile("zigbee-ed-router", "ZigBee, end device to router: Digi's measured 21 kb/s", 84, "measured", True,
               21000.0),
    AirProfile("zigbee-4hop", "ZigBee over 4 hops: Digi's measured 10 kb/s", 84, "measured", True, 10000.0),
)}
IDEAL = "ideal"  # no air model: every UART burst is delivered at once (rfv.sil.radio)
PROFILE_NAMES = (IDEAL, *PROFILES)
# The profile the firmware's default configuration is built for (firmware/core/src/config.cpp:
# API mode, TelemetryBatch frames of 100 bytes of RF data, 0x8B transmit statuses), so the one
# `rfv sil`, `rfv live` and `rfv stats` assume unless told otherwise. `rfv sil` derives its
# default from the firmware itself (radio_of_config(default_config())); this constant is for the
# host tools that do not load the firmware, and tests/host/test_default_radio.py proves the two
# agree.
DEFAULT_RADIO = "802.15.4"


def link_config(name: str, api: bool) -> dict:
    """The firmware configuration (rfv_config fields) of a board on this profile: TelemetryBatch
    frames filling the profile's RF data limit, and in API mode 0x8B transmit statuses. On
    ``ideal`` the batch link is off: one 32-byte Telemetry frame per period (in API mode
    xbee_samples_per_frame of them per request), no transmit statuses."""
    if name == IDEAL:
        return {"link_rf_payload": 0, "xbee_tx_status": 0}
    return {"link_rf_payload": profile(name).max_rf_payload, "xbee_tx_status": 1 if api else 0}


def radio_of_config(cfg) -> str:
    """The profile a firmware configuration (rfv_config) is built for: ``ideal`` without the
    batch link; else the first listed profile whose RF data limit is the configured batch size
    and whose acknowledgement matches the transmit statuses asked for (a 0x8B that can report a
    failure needs acknowledged unicast). The ZigBee variants differ in topology, not in what the
    board sends: an 84-byte configuration is ``zigbee`` (1 hop)."""
    if int(cfg.link_rf_payload) == 0:
        return IDEAL
    acks = int(cfg.xbee_mode) != 0 and int(cfg.xbee_tx_status) != 0
    found = [p.name for p in PROFILES.values()
             if p.max_rf_payload == int(cfg.link_rf_payload) and p.acks == acks]
    if not found:
        raise ValueError(f"link_rf_payload {int(cfg.link_rf_payload)} with xbee_tx_status {int(cfg.xbee_tx_status)} "
                         "matches no radio profile")
    return found[0]


def profile(name: str) -> AirProfile:
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown radio profile {name!r} (one of {', '.join(PROFILE_NAMES)})") from None


def split_api_frame(buf: bytearray, escaped: bool):
    """The first API frame at the start of ``buf`` (after skipping to a 0x7E): returns
    (raw length, frame data or None if broken), or None if it is not complete yet."""
    n = len(buf)
    if n < 4:
        return None
    if not escaped:
        length = (buf[1] << 8) | buf[2]
        if length == 0 or length > xbee.MAX_FRAME_DATA:
            return 1, None
        if n < length + 4:
            return None
        data = bytes(buf[3:3 + length])
        return length + 4, data if (sum(data) + buf[3 + length]) & 0xFF == 0xFF else None
    out = bytearray()
    j, target = 1, None
    while target is None or len(out) < target:
        if j >= n:
            return None
        b = buf[j]
        if b == xbee.START:
            return j, None  # a new frame starts inside this one: it was broken
        if b == xbee.ESCAPE:
            if j + 1 >= n:
                return None
            b = buf[j + 1] ^ 0x20
            j += 2
        else:
            j += 1
        out.append(b)
        if target is None and len(out) == 2:
            length = (out[0] << 8) | out[1]
            if length == 0 or length > xbee.MAX_FRAME_DATA:
                return 1, None
            target = length + 3
    data = bytes(out[2:-1])
    return j, data if (sum(data) + out[-1]) & 0xFF == 0xFF else None


@dataclass
class Packet:
    rf: bytes
    start: float  # board time the radio started it [s]
    end: float  # board time its air time ends (delivered to the laptop then) [s]
    frame_id: int
    status: int
    air_bytes: int


@functools.lru_cache(maxsize=None)
def _module_tables(prof: AirProfile, escaped: bool):
    """The numbers of ``prof`` the module's C implementation reads (rfv_air_config): air time
    [s] per (ack, backoff units, RF length), bytes radiated per (ack, RF length), and the 0x8B
    frames per (status kind, frame id), all from this module's own arithmetic and framing."""
    n_units = (1 << MAC_MIN_BE) if prof.kind == "phy" else 1
    lens = range(prof.max_rf_payload + 1)
    times = np.array([[[prof.air_time(n, float(u), bool(ack)) for n in lens] for u in range(n_units)]
                      for ack in (0, 1)], dtype=np.float64)
    nbytes = np.array([[prof.air_bytes(n, bool(ack)) for n in lens] for ack in (0, 1)], dtype=np.uint32)
    codes = (STATUS_OK, STATUS_MAC_ACK_FAILURE if prof.kind == "phy" else STATUS_NETWORK_ACK_FAILURE,
             STATUS_PAYLOAD_TOO_LARGE)
    frames = [[transmit_status(fid, code, escaped=escaped) for fid in range(256)] for code in codes]
    stride = max(len(f) for fs in frames for f in fs)
    table = np.zeros((len(codes), 256, stride), dtype=np.uint8)
    flens = np.zeros((len(codes), 256), dtype=np.uint8)
    for k, fs in enumerate(frames):
        for fid, f in enumerate(fs):
            table[k, fid, :len(f)] = np.frombuffer(f, dtype=np.uint8)
            flens[k, fid] = len(f)
    return n_units, times, nbytes, codes, table, flens


class BoardModule:
    """The board's XBee: serial receive buffer (CTS), packetiser, radio channel.

    The model runs in C (firmware/boards/hosted/air_module.cpp, one implementation for the
    simulated board's period-by-period path and for its many-period C calls); this class gives it
    the profile's numbers (air times, buffer size, CTS thresholds, statuses and their frames), the
    seeded CSMA-CA backoff draws, and reads its state back."""

    DRAW_BATCH = 256  # backoff draws fed to the C module at a time

    def __init__(self, prof: AirProfile, api: bool, escaped: bool = False, seed: int = 0,
                 faults=None, uart_bytes_per_period: float = 46.08):
        from rfv.firmware import air_module as am

        self.profile = prof
        self.api = api
        self.escaped = escaped
        self.faults = faults
        self.rng = np.random.default_rng(seed + 0xA1B)
        self.uart_bytes_per_period = uart_bytes_per_period
        self._am = am
        self._lib = lib = am.library()
        n_units, times, nbytes, codes, table, flens = _module_tables(prof, escaped)
        windows = np.array([w for w in (faults.loss_windows if faults is not None else [])], dtype=np.float64)
        windows = np.ascontiguousarray(windows.reshape(-1, 2))
        c = am.AirConfig()
        c.air_time, c.air_bytes = times.ctypes.data, nbytes.ctypes.data
        c.status_frames, c.status_lens = table.ctypes.data, flens.ctypes.data
        c.loss_windows, c.n_loss_windows = (windows.ctypes.data if len(windows) else None), len(windows)
        c.uart_bytes_per_period = uart_bytes_per_period
        c.max_rf_payload, c.serial_buffer = prof.max_rf_payload, SERIAL_BUFFER
        c.cts_margin, c.cts_reassert_free = CTS_MARGIN, CTS_REASSERT_FREE
        c.max_frame_data, c.n_units, c.status_stride = xbee.MAX_FRAME_DATA, n_units, table.shape[2]
        c.mac_retries = MAC_RETRIES
        c.status_codes[:] = codes
        c.api, c.escaped, c.acks = int(api), int(escaped), int(prof.acks)
        c.tx_request, c.tx_rf_offset, c.tx_options_offset = xbee.TRANSMIT_REQUEST, TX_RF_OFFSET, TX_RF_OFFSET - 1
        c.tx_option_disable_ack, c.start_byte, c.escape_byte = TX_OPTION_DISABLE_ACK, xbee.START, xbee.ESCAPE
        self._h = lib.rfv_air_create(ctypes.byref(c))  # copies the tables
        if not self._h:
            raise ValueError(f"radio profile {prof.name}: not a configuration the module model takes")
        self._n_units = n_units
        self._state = am.AirState()
        self._state_ptr = ctypes.byref(self._state)
        self._out = np.zeros(am.ADVANCE_MAX, dtype=am.PACKET_DTYPE)
        self._status_buf = ctypes.create_string_buffer(4096)

    def close(self) -> None:
        if getattr(self, "_h", None):
            self._lib.rfv_air_destroy(self._h)
            self._h = None

    def __del__(self):
        self.close()

    def state(self):
        """rfv_air_state now (counters, buffer and channel)."""
        self._lib.rfv_air_get_state(self._h, self._state_ptr)
        return self._state

    def ensure_draws(self, n: int) -> None:
        """At least ``n`` backoff draws fed to the C module, in the order the packets take them
        (``rng.integers(0, 2**macMinBE, size=k)`` is the same sequence as k scalar draws)."""
        if self._n_units <= 1:
            return
        have = self.state().draws
        if have < n:
            k = max(n - have, self.DRAW_BATCH)
            draws = self.rng.integers(0, self._n_units, size=k).astype(np.uint8).tobytes()
            self._lib.rfv_air_feed_draws(self._h, draws, len(draws))

    # ------------------------------------------------------------ serial side
    @property
    def fill(self) -> int:
        """Bytes in the serial receive buffer (packets not yet on the air included)."""
        st = self.state()
        return st.buf_n + st.ready_bytes

    @property
    def cts(self) -> bool:
        return bool(self.state().cts)

    def room(self) -> int:
        """Bytes the board may send before CTS is de-asserted (0 while it is de-asserted)."""
        return int(self._lib.rfv_air_room(self._h))

    def accept(self, data: bytes, t: float) -> None:
        """Bytes that arrived on the module's DIN in the period ending at board time ``t``: the
        bytes beyond the 174-byte buffer are dropped; in transparent mode the buffer is cut into
        packets of NP bytes and the rest is a packet when the UART idled (fewer bytes than its
        capacity in the period); in API mode each complete, checksum-valid 0x10 request is one
        packet (a broken frame is skipped, one with more RF data than NP refused with 0x74)."""
        self._lib.rfv_air_accept(self._h, bytes(data), len(data), t)

    def _packetise(self, t: float, idle: bool) -> None:
        self._lib.rfv_air_packetise(self._h, t, int(idle))

    # ------------------------------------------------------------ air side
    def _records(self, out: np.ndarray, n: int) -> list[Packet]:
        """The first ``n`` records of an rfv_air_packet array as Packets."""
        return [Packet(bytes(r["rf"][:r["len"]]), float(r["start"]), float(r["end"]), int(r["frame_id"]),
                       int(r["status"]), int(r["air_bytes"])) for r in out[:n]]

    def advance(self, t: float) -> list[Packet]:
        """Runs the radio up to board time ``t``; returns the packets whose air time ended by
        then (delivered, or failed inside a loss window), in order. A packet takes the channel
        when it is free, after a CSMA-CA backoff (802.15.4: 0..7 unit periods, seeded); an
        acknowledged one started inside a loss window fails after its retries."""
        st = self.state()
        if st.ready_n:
            self.ensure_draws(st.ready_n + 1)
        n = self._lib.rfv_air_advance(self._h, t, self._out.ctypes.data, len(self._out))
        return self._records(self._out, n) if n else []

    def flush(self, t: float) -> list[Packet]:
        """Everything still buffered goes out after board time ``t`` (the end of a run)."""
        self._packetise(t, idle=True)
        out = []
        while True:
            st = self.state()
            if not (st.ready_n or st.flight_n):
                return out
            t = max(t, st.free_at) + 0.002
            out += self.advance(t)

    def utilisation(self, t: float) -> float:
        """Fraction of the time up to board time ``t`` (or to the end of the last packet, if
        later) the radio channel was busy with this module's packets."""
        st = self.state()
        span = max(t, st.free_at)
        return st.busy_s / span if span > 0 else 0.0

    @property
    def has_status(self) -> bool:
        return self.state().status_n > 0

    def take_statuses(self) -> bytes:
        """0x8B frames the module wrote to the board's UART since the last call."""
        out = b""
        while True:
            n = self._lib.rfv_air_take_statuses(self._h, self._status_buf, len(self._status_buf))
            if not n:
                return out
            out += self._status_buf.raw[:n]

    def __getattr__(self, name):
        # the counters of rfv_air_state (bytes_in, bytes_dropped, frames_broken, packets, rf_bytes,
        # air_bytes, busy_s, status_failed, too_large, free_at)
        if name in _STATE_FIELDS:
            return getattr(self.state(), name)
        raise AttributeError(name)


_STATE_FIELDS = {"free_at", "busy_s", "bytes_in", "bytes_dropped", "frames_broken", "packets", "rf_bytes",
                 "air_bytes", "status_failed", "too_large"}
TX_RF_OFFSET = 14  # 0x10 request: type, frame id, dest64 (8), dest16 (2), radius, options


def transmit_status(frame_id: int, status: int = STATUS_OK, retries: int = 0, escaped: bool = False) -> bytes:
    """0x8B transmit status: frame id, 16-bit destination 0xFFFE, retry count, delivery status,
    discovery status 0 (no overhead)."""
    return xbee.api_frame(bytes((0x8B, frame_id, 0xFF, 0xFE, retries, status, 0x00)), escaped)
