"""Incremental stream decoder: bytes as they come off the serial port -> CRC-checked frames.

    dec = StreamDecoder()            # mode "auto": plain byte stream or XBee API, detected
    for chunk in port_reads:
        for frame in dec.feed(chunk):
            ...                      # frame.name, .msg_id, .seq, .fields (SI), .offset
    dec.finish()                     # end of input: frames still complete in the buffer

Framing rules (docs/protocol.md): a frame is accepted only if its msg_id is known, its len
equals that message's payload size and its CRC matches; on any failure only the sync byte is
dropped and the search resumes at the next byte. Counters: `frames`, `crc_failures`,
`seq_gaps` (frames lost, from the sequence numbers), `bytes_discarded`, `restarts`.

Board restarts: a Telemetry frame flagged `streaming_restarted` (the first after the board
booted: its seq and t_board restart) that is not the first Telemetry frame decoded is a
restart: counted in `restarts`, and the sequence step into it is not counted as lost frames.
So is a TelemetryBatch frame whose first sample index is behind the previous batch's
(`index_went_back`: the flagged batch itself may be lost). The telemetry table numbers the boot
segments (column `boot`) and unwraps each on its own (table.py). bulk.py applies the same rules;
the C++ FrameParser the flag rule.

Input modes: "plain" (transparent XBee: our frames split anywhere), "api" (XBee API receive
frames 0x90/0x80/0x81, escaped (AP=2) or not, our frames split anywhere across them) or
"auto": API as soon as a valid API receive frame is seen, plain once DETECT_WINDOW bytes
contain none (or at finish()). Frames held during detection are returned when it ends.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

from rfv.protocol import batch as batch_codec
from rfv.protocol import codec
from rfv.protocol import generated as g
from rfv.protocol.crc import crc16
from rfv.protocol.xbee import ApiFrameParser

# Enough bytes to hold a whole API frame (escaped, up to 2 x 300 bytes) from any start point
# (messages.toml [link]).
DETECT_WINDOW = g.LINK["api_detect_window"]

_LEN_RANGE = {m.id: (m.min_payload, m.max_payload) for m in g.MESSAGES.values()}
_BATCH_IDS = {m.id for m in g.MESSAGES.values() if m.batch is not None}
_BATCH_FLAGS_OFFSET = {}  # batch id -> payload offset of the first sample's flags
for _m in g.MESSAGES.values():
    if _m.batch is not None:
        _lay = batch_codec.layout(_m.name)
        _tf = _lay.fields[_lay.time_index]
        _ff = next(f for f in _lay.fields if f.bits == "TelemetryFlags")
        _BATCH_FLAGS_OFFSET[_m.id] = (_lay.header_size + _lay.descriptor_size + _ff.offset
                                      - (_tf.size if _ff.offset > _tf.offset else 0))
_TEL_ID = g.MESSAGES["Telemetry"].id
_FLAGS_OFFSET = next(f.offset for f in g.MESSAGES["Telemetry"].fields if f.bits == "TelemetryFlags")
RESTART_MASK = 1 << g.BITS["TelemetryFlags"]["streaming_restarted"]
INDEX_SPAN = 1 << 32  # a batch's first_index is a u32 (2 ms samples: it wraps after 99 days)


def index_went_back(last, index):
    """A batch whose first sample index is behind the previous batch's: the board restarted,
    even when the batch flagged streaming_restarted was lost (a reset that cut an API frame to
    the XBee costs the module the next frame too, in API mode 1). `last` None (no earlier
    batch) is never a restart; on numpy arrays it works element by element."""
    return last is not None and (index - last) % INDEX_SPAN >= INDEX_SPAN // 2
_NAME_BY_ID = {m.id: m.name for m in g.MESSAGES.values()}
MODES = ("auto", "plain", "api", "api_escaped", "api_unescaped")


@dataclass
class Frame:
    name: str
    msg_id: int
    seq: int
    fields: dict  # physical values, SI units; wrap fields as sent (angles modulo 2 pi)
    offset: int  # input offset of the sync byte (API mode: of the API frame that carried it)
    raw: dict = field(default_factory=dict, repr=False)  # wire values (integers)
    batch: batch_codec.DecodedBatch | None = field(default=None, repr=False)  # batch messages


class FrameScanner:
    """Plain frame search over one byte stream (transparent mode, or the RF data in API mode)."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._base = 0  # stream offset of _buf[0]
        self.frames = 0
        self.crc_failures = 0
        self.seq_gaps = 0
        self.bytes_discarded = 0
        self.restarts = 0
        self._last_seq: int | None = None
        self._have_telemetry = False
        self._last_index: int | None = None  # first sample index of the previous batch frame

    def feed(self, data: bytes, final: bool = False) -> list[tuple[int, int, int, bytes]]:
        """New bytes -> [(stream offset, msg_id, seq, payload)] of the frames completed."""
        buf = self._buf
        buf += data
        out = []
        pos = 0
        n = len(buf)
        while True:
            i = buf.find(g.SYNC, pos)
            if i < 0:
                self.bytes_discarded += n - pos
                pos = n
                break
            self.bytes_discarded += i - pos
            pos = i
            if n - i < g.HEADER_SIZE:
                if final:
                    pos = i + 1
                    self.bytes_discarded += 1
                    continue
                break
            mid = buf[i + 2]
            size = buf[i + 1]
            lo, hi = _LEN_RANGE.get(mid, (1, 0))
            if not lo <= size <= hi:
                pos = i + 1
                self.bytes_discarded += 1
                continue
            total = size + g.FRAME_OVERHEAD
            if n - i < total:
                if final:
                    pos = i + 1
                    self.bytes_discarded += 1
                    continue
                break
            if mid in _BATCH_IDS and batch_codec.expected_payload_size(
                    bytes(buf[i + 4:i + 4 + size]), mid) != size:
                pos = i + 1
                self.bytes_discarded += 1
                continue
            if crc16(buf[i + 1:i + total - 2]) != buf[i + total - 2] | (buf[i + total - 1] << 8):
                self.crc_failures += 1
                pos = i + 1
                self.bytes_discarded += 1
                continue
            seq = buf[i + 3]
            restart = False
            if mid == _TEL_ID:
                restart = self._have_telemetry and bool(buf[i + 4 + _FLAGS_OFFSET] & RESTART_MASK)
                self._have_telemetry = True
            elif mid in _BATCH_IDS:
                index = int.from_bytes(buf[i + 4:i + 8], "little")
                restart = self._have_telemetry and (bool(buf[i + 4 + _BATCH_FLAGS_OFFSET[mid]] & RESTART_MASK)
                                                    or index_went_back(self._last_index, index))
                self._have_telemetry = True
                self._last_index = index
            if restart:
                self.restarts += 1
            elif self._last_seq is not None:
                self.seq_gaps += (seq - self._last_seq - 1) & 0xFF
            self._last_seq = seq
            self.frames += 1
            out.append((self._base + i, buf[i + 2], seq, bytes(buf[i + 4:i + 4 + size])))
            pos = i + total
        del buf[:pos]
        self._base += pos
        return out

    @property
    def pending(self) -> int:
        return len(self._buf)


class StreamDecoder:
    """See the module docstring."""

    def __init__(self, mode: str = "auto", detect_window: int = DETECT_WINDOW) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}")
        self.requested_mode = mode
        self.detect_window = detect_window
        self.mode: str | None = None  # "plain" or "api" once known
        self._scanner = FrameScanner()
        self._api: ApiFrameParser | None = None
        self._detect: bytearray | None = None
        self._rf_map: list[tuple[int, int]] = []  # (RF stream offset, input offset of API frame)
        self._rf_keys: list[int] = []
        self._rf_len = 0
        self._rf_packets = 0
        self._plain_bytes = 0
        if mode == "plain":
            self.mode = "plain"
        elif mode.startswith("api"):
            self.mode = "api"
            self._api = ApiFrameParser({"api": None, "api_escaped": True, "api_unescaped": False}[mode])
        else:
            self._detect = bytearray()
            self._seen = 0
            self._trial = ApiFrameParser()

    # ------------------------------------------------------------------ counters
    @property
    def frames(self) -> int:
        return self._scanner.frames

    @property
    def crc_failures(self) -> int:
        return self._scanner.crc_failures

    @property
    def seq_gaps(self) -> int:
        return self._scanner.seq_gaps

    @property
    def restarts(self) -> int:
        """Board restarts seen (module docstring)."""
        return self._scanner.restarts

    @property
    def bytes_discarded(self) -> int:
        """Input bytes that were not part of any accepted frame (API framing bytes excluded)."""
        return self._scanner.bytes_discarded + (self._api.bytes_discarded if self._api else 0)

    @property
    def api_frames(self) -> int:
        return self._api.frames if self._api else 0

    @property
    def rf_packets(self) -> int:
        """RF packets received: API mode, the receive frames that carried RF data; plain, the
        frames (a board sends one frame per packet and idles between them, so the laptop
        XBee's packetiser cuts there)."""
        return self._rf_packets if self.mode == "api" else self._scanner.frames

    @property
    def rf_bytes(self) -> int:
        """RF data bytes received: API mode, the receive frames' RF data; plain, every byte fed."""
        return self._rf_len if self.mode == "api" else self._plain_bytes

    # ------------------------------------------------------------------ input
    def feed(self, data: bytes) -> list[Frame]:
        """Decode the next bytes of input; returns the frames completed by them."""
        return self._frames(self.feed_found(data))

    def finish(self) -> list[Frame]:
        """End of input: returns the frames that can still be completed; the rest is discarded."""
        return self._frames(self.finish_found())

    def feed_found(self, data: bytes) -> list[tuple[int, int, int, bytes]]:
        """feed() without the payload decoding: [(input offset, msg_id, seq, payload)] of the
        frames completed (CRC-checked, counted), for a decoder of its own (rfv.protocol.block)."""
        if self.mode is None:
            return self._feed_detect(bytes(data), final=False)
        if self.mode == "plain":
            self._plain_bytes += len(data)
            return self._scanner.feed(data)
        return self._feed_api(self._api.feed(data))

    def finish_found(self) -> list[tuple[int, int, int, bytes]]:
        """finish() without the payload decoding (see feed_found)."""
        out: list[tuple[int, int, int, bytes]] = []
        if self.mode is None:
            out += self._feed_detect(b"", final=True)
        if self.mode == "api":
            out += self._feed_api(self._api.finish())
        out += self._mapped(self._scanner.feed(b"", final=True),
                            None if self.mode == "plain" else self._rf_offset)
        return out

    def _feed_detect(self, data: bytes, final: bool) -> list[tuple[int, int, int, bytes]]:
        # Only the first detect_window bytes decide (bulk.detect_mode decides the same way).
        room = self.detect_window - self._seen
        head, rest = data[:room], data[room:]
        self._seen += len(head)
        self._detect += data
        api_frames = self._trial.feed(head)
        if final and self._seen < self.detect_window and not rest:
            api_frames += self._trial.finish()
        if any(f.rf_data is not None for f in api_frames):
            self.mode = "api"
            self._api = self._trial
            self._detect = None
            out = self._feed_api(api_frames)
            if rest:
                out += self._feed_api(self._api.feed(rest))
            return out
        if final or self._seen >= self.detect_window:
            self.mode = "plain"
            held = bytes(self._detect)
            self._detect = None
            self._trial = None
            self._plain_bytes += len(held)
            return self._scanner.feed(held)
        return []

    def _feed_api(self, api_frames) -> list[tuple[int, int, int, bytes]]:
        out: list[tuple[int, int, int, bytes]] = []
        for af in api_frames:
            rf = af.rf_data
            if rf is None or not rf:
                continue
            self._rf_keys.append(self._rf_len)
            self._rf_map.append((self._rf_len, af.offset))
            self._rf_len += len(rf)
            self._rf_packets += 1
            out += self._mapped(self._scanner.feed(rf), self._rf_offset)
        # keep only the mapping entries the scanner's buffer can still refer to
        keep_from = self._rf_len - self._scanner.pending
        k = bisect.bisect_right(self._rf_keys, keep_from) - 1
        if k > 0:
            del self._rf_keys[:k]
            del self._rf_map[:k]
        return out

    def _rf_offset(self, rf_pos: int) -> int:
        k = bisect.bisect_right(self._rf_keys, rf_pos) - 1
        return self._rf_map[max(k, 0)][1]

    @staticmethod
    def _mapped(found, offset_map) -> list[tuple[int, int, int, bytes]]:
        """`found` with its RF stream offsets mapped to input offsets (API mode)."""
        if offset_map is None:
            return found
        return [(offset_map(pos), msg_id, seq, payload) for pos, msg_id, seq, payload in found]

    def _frames(self, found) -> list[Frame]:
        out = []
        for pos, msg_id, seq, payload in found:
            decoded = None
            if msg_id in _BATCH_IDS:
                decoded = batch_codec.decode_batch(payload, msg_id)
                raw = codec.decode_raw(msg_id, payload[:g.MESSAGES_BY_ID[msg_id].payload_size])
            else:
                raw = codec.decode_raw(msg_id, payload)
            out.append(Frame(name=_NAME_BY_ID[msg_id], msg_id=msg_id, seq=seq,
                             fields=codec.physical_fields(msg_id, raw), offset=pos, raw=raw,
                             batch=decoded))
        return out


def telemetry_samples(frames) -> list[Frame]:
    """Every telemetry sample among ``frames``, in order, as Telemetry frames: a Telemetry frame
    as it is, a TelemetryBatch expanded into one frame per sample with the wire values of that
    sample (so the physical values a Telemetry frame of it has), the batch's seq and offset."""
    tel_id = g.MESSAGES["Telemetry"].id
    out = []
    for f in frames:
        if f.msg_id == tel_id:
            out.append(f)
        elif f.batch is not None:
            b = f.batch
            for i in range(b.count):
                raw = {name: int(v[i]) for name, v in b.raw.items()}
                out.append(Frame("Telemetry", tel_id, f.seq, codec.physical_fields(tel_id, raw), f.offset, raw))
    return out


def decode_all(data: bytes, mode: str = "auto") -> tuple[list[Frame], StreamDecoder]:
    """Decode a whole byte string with the stream decoder (feed + finish)."""
    dec = StreamDecoder(mode)
    frames = dec.feed(data)
    frames += dec.finish()
    return frames, dec
