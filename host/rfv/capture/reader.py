"""Read an rfv capture, complete or not, damaged or not.

`read_capture` maps the file and reads it in two passes:

* The summary (when the file was closed: footer at the end, summary section before it) gives
  the channels and the chunk index (offset, length and time span of every chunk, and where
  its message index is). Every chunk listed there is read at its offset, so a damaged record
  between chunks, or a damaged opcode byte of a chunk, loses nothing; a chunk whose contents
  are damaged (bad CRC, undecodable compression) is reported with the exact number of
  telemetry samples it held (from its message index).
* A pass over the top-level records (opcode u8, length u64, body: the MCAP framing) reads the
  header and metadata, and, when there is no summary (a recording that was killed), the chunks.
  Where a record cannot be read (unknown opcode, length past the end of the file, bad CRC or
  compression), the reader resynchronises on the next record that checks out as a complete
  chunk (opcode, length, decompressed size and CRC all agree) or on a chunk the index lists,
  reports the skipped bytes as damage and goes on.

Chunk contents are pulled out with a struct scan (message indexes are not needed for that), so
an hour of 500 Hz telemetry reads in seconds; the other records with rfv.capture.mcap_records
(the official mcap.records read them the same way, but cost start-up time to import). States: "complete" (closed, no damage),
"unclosed" (no summary: killed while recording; everything flushed is read), "damaged" (some
records could not be read; everything else was) and "truncated" (the file ends inside a
record: everything before it is read). `Capture.damage_report` says what, where (byte offsets
and host time) and how many samples.
"""

from __future__ import annotations

import functools
import mmap
import os
import struct
import zlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from mcap.opcode import Opcode

from rfv.capture import topics
from rfv.capture.mcap_records import (Channel, Chunk, ChunkIndex, read_channel, read_chunk,
                                      read_chunk_index, read_header, read_metadata, read_schema)
from rfv.errors import RfvError
from rfv.transport.events import LinkEvent

if TYPE_CHECKING:  # annotations only: numpy is imported where arrays are made
    import numpy as np

MAGIC = b"\x89MCAP0\r\n"
_MSG_HEAD = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time
_REC_HEAD = struct.Struct("<BQ")  # opcode, length
_FOOTER_LEN = 9 + 20  # footer record: summary_start u64, summary_offset_start u64, crc u32
#: Opcodes an MCAP data or summary section may hold (MCAP spec, "Records").
_KNOWN_OPCODES = frozenset(int(o) for o in Opcode)
#: Largest chunk (decompressed) the reader accepts while resynchronising [bytes].
_MAX_CHUNK = 1 << 30
#: Byte patterns at offset 37 of a chunk record (after opcode, length, start/end time,
#: uncompressed size and CRC): the length-prefixed compression name.
_CHUNK_MARKS = (b"\x04\x00\x00\x00zstd", b"\x03\x00\x00\x00lz4")
_MARK_AT = 9 + 8 + 8 + 8 + 4


class _Bad(Exception):
    """A record that cannot be read (the message says why)."""


@dataclass
class RawStream:
    """The received bytes: `data` is every /rfv/raw message concatenated in order;
    message i starts at data offset `starts[i]` and was received at host time `t_ns[i]`.
    `holes`: data offsets where damaged capture records were cut out (bytes missing there).

    The reader collects these as lists (`t_ns_list`, `starts_list`, `holes_list`); the numpy
    arrays `t_ns`, `starts` and `holes` are made from them on first use, so a command that only
    walks the messages (rfv replay --to-port) does not import numpy."""

    data: bytes
    t_ns_list: list
    starts_list: list
    holes_list: list = field(default_factory=list)

    @functools.cached_property
    def t_ns(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.t_ns_list, dtype=np.int64)

    @functools.cached_property
    def starts(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.starts_list, dtype=np.int64)

    @functools.cached_property
    def holes(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.holes_list, dtype=np.int64)

    def host_time_ns(self, offsets: np.ndarray) -> np.ndarray:
        """Host receive time (ns) of the bytes at the given data offsets."""
        import numpy as np

        if len(self.starts_list) == 0:
            return np.zeros(len(offsets), dtype=np.int64)
        idx = np.searchsorted(self.starts, np.asarray(offsets), side="right") - 1
        return self.t_ns[np.clip(idx, 0, len(self.t_ns) - 1)]


@dataclass
class Damage:
    """One damaged stretch of a capture.

    start, end:     file byte offsets of the bytes that could not be read ([start, end)).
    what:           why they could not be read.
    samples:        telemetry samples lost there (None: unknown); `exact` False when estimated
                    from the host-time gap at the capture's telemetry rate.
    t0_ns, t1_ns:   host receive time of the last message before and the first after the
                    damage (0: unknown).
    """

    start: int
    end: int
    what: str
    samples: int | None = 0
    exact: bool = True
    t0_ns: int = 0
    t1_ns: int = 0

    def describe(self, t_origin_ns: int = 0) -> str:
        where = f"bytes {self.start}-{self.end}"
        if self.t0_ns and self.t1_ns and t_origin_ns:
            where += (f" (host time {(self.t0_ns - t_origin_ns) / 1e9:.3f}-"
                      f"{(self.t1_ns - t_origin_ns) / 1e9:.3f} s)")
        if self.samples is None:
            lost = "telemetry samples lost: unknown"
        elif self.samples == 0:
            lost = "no samples lost"
        else:
            lost = f"{'' if self.exact else 'about '}{self.samples} telemetry samples lost"
        return f"{where}: {self.what}; {lost}"


@dataclass
class Capture:
    path: str
    size: int
    state: str = "complete"  # "complete", "unclosed", "damaged" or "truncated"
    stop_offset: int = 0  # end of the last good record read
    damage: str = ""  # first damage, one phrase (empty if none)
    damages: list = field(default_factory=list)  # [Damage], in file order
    library: str = ""
    closed: bool = False  # footer and summary present
    metadata: dict = field(default_factory=dict)
    channels: dict = field(default_factory=dict)  # topic -> Channel
    schemas: dict = field(default_factory=dict)  # schema id -> Schema
    raw: RawStream | None = None
    messages: dict = field(default_factory=dict)  # topic -> list[(log_ns, publish_ns, bytes)]
    counts: dict = field(default_factory=dict)  # topic -> number of messages
    link_events: list = field(default_factory=list)

    @property
    def damaged(self) -> bool:
        """True when part of the file could not be read (state "damaged" or "truncated")."""
        return self.state in ("damaged", "truncated")

    @property
    def samples_lost(self) -> int:
        """Telemetry samples lost to damage (exact or estimated; unknown counts as 0)."""
        return sum(d.samples or 0 for d in self.damages)

    @property
    def duration_s(self) -> float:
        if self.raw is None or len(self.raw.t_ns_list) < 2:
            return 0.0
        return float(self.raw.t_ns_list[-1] - self.raw.t_ns_list[0]) / 1e9

    def damage_report(self) -> list[str]:
        """One line per damaged stretch (empty for an undamaged file)."""
        t0 = int(self.raw.t_ns_list[0]) if self.raw is not None and self.raw.t_ns_list else 0
        return [d.describe(t0) for d in self.damages]

    def notice(self) -> str | None:
        """One line about an incomplete or damaged file, or None for a complete one."""
        if self.state == "unclosed":
            return (f"{self.path} was not closed (recording interrupted): read all "
                    f"{self.stop_offset} bytes, {self.duration_s:.1f} s of data")
        if self.state in ("damaged", "truncated"):
            n = len(self.damages)
            lost = self.samples_lost
            exact = all(d.exact for d in self.damages)
            unknown = any(d.samples is None for d in self.damages)
            head = (f"{self.path} is truncated at byte {self.stop_offset} of {self.size} "
                    f"({self.damage})" if self.state == "truncated" and n == 1 else
                    f"{self.path} is damaged ({n} damaged stretch{'es' if n > 1 else ''}, "
                    f"first at byte {self.damages[0].start} of {self.size}: {self.damage})")
            return (f"{head}: read {self.duration_s:.1f} s, everything intact recovered; "
                    + ("samples lost: unknown" if unknown else
                       f"{'' if exact else 'about '}{lost} telemetry samples lost"))
        return None


def _decompress(chunk: Chunk) -> bytes:
    if chunk.compression == "":
        data = chunk.data
    elif chunk.compression == "zstd":
        import zstandard
        data = zstandard.decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        import lz4.frame
        data = lz4.frame.decompress(chunk.data)
    else:
        raise _Bad(f"unsupported chunk compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size:
        raise _Bad("chunk size mismatch")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise _Bad("chunk CRC mismatch")
    return data


def _read_chunk(mm, pos: int, end: int, check_opcode: bool = True) -> tuple[Chunk, bytes, int]:
    """The chunk record at `pos` (not past `end`): (chunk, decompressed data, record length)."""
    if pos + 9 > end:
        raise _Bad("file ends inside a record header")
    op, length = _REC_HEAD.unpack_from(mm, pos)
    if check_opcode and op != Opcode.CHUNK:
        raise _Bad(f"expected a chunk, found opcode 0x{op:02x}")
    if pos + 9 + length > end:
        raise _Bad("chunk runs past the end of the file")
    try:
        chunk = read_chunk(mm[pos + 9:pos + 9 + length])
        if chunk.uncompressed_size > _MAX_CHUNK:
            raise _Bad("implausible chunk size")
        data = _decompress(chunk)
    except _Bad:
        raise
    except Exception as exc:  # struct.error, zstandard.ZstdError, UnicodeDecodeError, ...
        raise _Bad(f"unreadable chunk ({exc or type(exc).__name__})") from None
    return chunk, data, 9 + length


def _records_in(data: bytes):
    """(opcode, body start, body end) of each record inside a chunk's decompressed data."""
    pos, end = 0, len(data)
    unpack = _REC_HEAD.unpack_from
    while pos < end:
        if pos + 9 > end:
            raise _Bad("record header runs past the end of its chunk")
        op, length = unpack(data, pos)
        body = pos + 9
        pos = body + length
        if pos > end:
            raise _Bad("record runs past the end of its chunk")
        yield op, body, pos


@dataclass
class _Summary:
    channels: dict  # id -> Channel
    schemas: dict  # id -> Schema
    chunks: list  # [ChunkIndex] in file order
    data_end: int  # summary start: the data section ends before it


def _read_summary(mm, size: int):
    """The summary section of a closed file, or (None, why) when there is none or it is damaged."""
    if size < len(MAGIC) * 2 + _FOOTER_LEN or mm[size - len(MAGIC):size] != MAGIC:
        return None, ""
    fpos = size - len(MAGIC) - _FOOTER_LEN
    op, length = _REC_HEAD.unpack_from(mm, fpos)
    if op != Opcode.FOOTER or length != 20:
        return None, "footer damaged"
    summary_start, _offsets, _crc = struct.unpack_from("<QQI", mm, fpos + 9)
    if summary_start == 0:
        return None, ""
    if not len(MAGIC) <= summary_start <= fpos:
        return None, "footer damaged (summary offset outside the file)"
    out = _Summary({}, {}, [], summary_start)
    pos = summary_start
    try:
        while pos < fpos:
            op, length = _REC_HEAD.unpack_from(mm, pos)
            if op not in _KNOWN_OPCODES or pos + 9 + length > fpos:
                raise _Bad(f"bad record at byte {pos}")
            body = mm[pos + 9:pos + 9 + length]
            if op == Opcode.CHANNEL:
                ch = read_channel(body)
                out.channels[ch.id] = ch
            elif op == Opcode.SCHEMA:
                sc = read_schema(body)
                out.schemas[sc.id] = sc
            elif op == Opcode.CHUNK_INDEX:
                ci = read_chunk_index(body)
                if not (len(MAGIC) <= ci.chunk_start_offset
                        and ci.chunk_start_offset + ci.chunk_length <= summary_start):
                    raise _Bad(f"chunk index entry outside the data section at byte {pos}")
                out.chunks.append(ci)
            pos += 9 + length
    except Exception as exc:
        return None, f"summary damaged ({exc})"
    out.chunks.sort(key=lambda c: c.chunk_start_offset)
    return out, ""


def _index_count(mm, ci: ChunkIndex, channel_id: int | None, limit: int) -> int | None:
    """Messages of `channel_id` in the chunk of `ci`, from its message index (None: unreadable)."""
    if channel_id is None:
        return None
    off = ci.message_index_offsets.get(channel_id)
    if off is None:
        return 0  # the chunk has no message on that channel
    try:
        op, length = _REC_HEAD.unpack_from(mm, off)
        ch, nbytes = struct.unpack_from("<HI", mm, off + 9)
    except struct.error:
        return None
    if op != Opcode.MESSAGE_INDEX or ch != channel_id or nbytes % 16 or off + 15 + nbytes > limit \
            or length != 6 + nbytes:
        return None
    return nbytes // 16


def read_capture(path: str, *, keep: tuple[str, ...] = (), progress: bool = False) -> Capture:
    """Read `path`. Raw bytes are always collected; messages of the topics in `keep`
    (e.g. topics.TELEMETRY) are kept in `Capture.messages`; /rfv/link and every non-raw
    topic other than telemetry are always kept. Message counts cover every topic.

    Raises RfvError for a file that does not exist, is empty, is not MCAP, or is MCAP but
    not an rfv capture (no /rfv/raw channel).
    """
    path = str(path)
    try:
        size = os.path.getsize(path)
        f = open(path, "rb")
    except OSError as exc:
        raise RfvError(f"cannot read {path}: {exc.strerror or exc}") from None
    with f:
        head = f.read(len(MAGIC))
        if not head:
            raise RfvError(f"{path} is empty: not a capture")
        if head != MAGIC:
            raise RfvError(f"{path} is not an rfv capture (not an MCAP file: it starts with "
                           f"{head[:8]!r})")
        cap = Capture(path=path, size=size)
        bar = None
        if progress and size > 8 * 2**20:
            from tqdm import tqdm
            bar = tqdm(total=size, unit="B", unit_scale=True, desc=os.path.basename(path),
                       leave=False)
        mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        try:
            _Scan(mm, cap, set(keep), bar).run()
        finally:
            mm.close()
            if bar is not None:
                bar.close()
    if topics.RAW not in cap.channels:
        if cap.damaged and not cap.channels:
            raise RfvError(f"{path} is damaged at byte {cap.damages[0].start} before any channel "
                           f"was defined ({cap.damage}): nothing to read")
        raise RfvError(f"{path} is an MCAP file but not an rfv capture (no {topics.RAW} channel)")
    return cap


class _Scan:
    def __init__(self, mm, cap: Capture, keep: set, bar):
        self.mm, self.cap, self.keep, self.bar = mm, cap, keep, bar
        self.by_id: dict[int, str] = {}
        self.raw_id = -1
        self.raw_parts: list[bytes] = []
        self.raw_t: list[int] = []
        self.holes: list[int] = []
        self.kept: dict[int, list] = {}
        self.counts: dict[int, int] = {}
        self.bar_at = 0

    # -- channels and chunk contents ---------------------------------------------------
    def add_channel(self, ch: Channel) -> None:
        if ch.id in self.by_id:
            return
        self.by_id[ch.id] = ch.topic
        self.cap.channels[ch.topic] = ch
        if ch.topic == topics.RAW:
            self.raw_id = ch.id
        elif ch.topic != topics.TELEMETRY or ch.topic in self.keep:
            self.kept.setdefault(ch.id, [])
        self.counts.setdefault(ch.id, 0)

    def scan_chunk(self, data: bytes) -> None:
        """Every record of one chunk (already decompressed and CRC-checked)."""
        unpack_msg = _MSG_HEAD.unpack_from
        counts, kept, raw_parts, raw_t = self.counts, self.kept, self.raw_parts, self.raw_t
        raw_id = self.raw_id
        message = Opcode.MESSAGE
        for op, body, end in _records_in(data):
            if op == message:
                ch, _seq, log_ns, pub_ns = unpack_msg(data, body)
                counts[ch] = counts.get(ch, 0) + 1
                if ch == raw_id:
                    raw_parts.append(data[body + 22:end])
                    raw_t.append(log_ns)
                elif ch in kept:
                    kept[ch].append((log_ns, pub_ns, data[body + 22:end]))
            elif op == Opcode.CHANNEL:
                self.add_channel(read_channel(data[body:end]))
                raw_id = self.raw_id
            elif op == Opcode.SCHEMA:
                sc = read_schema(data[body:end])
                self.cap.schemas.setdefault(sc.id, sc)

    def take_chunk(self, data: bytes) -> None:
        """scan_chunk, all or nothing: a chunk whose records do not parse adds nothing."""
        marks = (len(self.raw_parts), {k: len(v) for k, v in self.kept.items()}, dict(self.counts))
        try:
            self.scan_chunk(data)
        except Exception as exc:
            del self.raw_parts[marks[0]:], self.raw_t[marks[0]:]
            for k, v in self.kept.items():
                del v[marks[1].get(k, 0):]
            self.counts.clear()
            self.counts.update(marks[2])
            raise _Bad(f"damaged records inside a chunk ({exc or type(exc).__name__})") from None

    def progress(self, pos: int) -> None:
        if self.bar is not None and pos - self.bar_at > 2**20:
            self.bar.update(pos - self.bar_at)
            self.bar_at = pos

    # -- the two passes ----------------------------------------------------------------
    def run(self) -> None:
        mm, cap = self.mm, self.cap
        size = len(mm)
        summary, why = _read_summary(mm, size)
        notes: list[Damage] = []
        if why:
            notes.append(Damage(size - _FOOTER_LEN - len(MAGIC), size, why, 0))
        if summary is not None:
            cap.closed = True
            cap.schemas.update(summary.schemas)
            for ch in sorted(summary.channels.values(), key=lambda c: c.id):
                self.add_channel(ch)
        index_offsets = [c.chunk_start_offset for c in summary.chunks] if summary else []
        data_end = summary.data_end if summary else size
        regions, tail_cut = self.linear(data_end, index_offsets, summary is not None)
        damages: list[Damage] = []
        if summary is not None:
            tel_id = next((i for i, t in self.by_id.items() if t == topics.TELEMETRY), None)
            bad_chunks = []
            for ci in summary.chunks:
                self.progress(ci.chunk_start_offset)
                try:
                    _, data, length = _read_chunk(mm, ci.chunk_start_offset, data_end,
                                                  check_opcode=False)
                    if length != ci.chunk_length:
                        raise _Bad("chunk length differs from the index")
                    self.take_chunk(data)
                except _Bad as exc:
                    self.holes.append(sum(len(p) for p in self.raw_parts))
                    n = _index_count(mm, ci, tel_id, data_end)
                    d = Damage(ci.chunk_start_offset, ci.chunk_start_offset + ci.chunk_length,
                               f"chunk {str(exc)}" if not str(exc).startswith("chunk") else str(exc),
                               n, True, ci.message_start_time, ci.message_end_time)
                    if n is None:
                        d.samples, d.exact = self.estimate(ci.message_start_time,
                                                           ci.message_end_time)
                    damages.append(d)
                    bad_chunks.append(ci)
            # framing damage the index read around: nothing lost unless it holds a bad chunk
            for start, end, what in regions:
                if not any(start <= c.chunk_start_offset < end for c in bad_chunks):
                    damages.append(Damage(start, end, what + " (the chunks there were read "
                                          "through the index)", 0))
        else:
            for start, end, what, t0, t1 in regions:
                n, exact = self.estimate(t0, t1) if t0 and t1 else (None, False)
                damages.append(Damage(start, end, what, n, exact, t0, t1))
        damages += [Damage(start, end, what, 0, True) for start, end, what in self.skipped]
        damages += notes
        damages.sort(key=lambda d: d.start)
        cap.damages = damages
        if damages:
            cap.state = "truncated" if tail_cut and len(damages) == 1 else "damaged"
            cap.damage = damages[0].what
        elif not cap.closed:
            cap.state = "unclosed"
        self.finish()

    def estimate(self, t0: int, t1: int) -> tuple[int | None, bool]:
        """Telemetry samples in the host-time span [t0, t1] ns at the rate of what was read."""
        tel = self.counts.get(next((i for i, t in self.by_id.items() if t == topics.TELEMETRY),
                                   -1), 0)
        if not (t0 and t1 and t1 > t0 and len(self.raw_t) > 1 and tel):
            return None, False
        span = (max(self.raw_t) - min(self.raw_t)) / 1e9
        if span <= 0:
            return None, False
        return int(round((t1 - t0) / 1e9 * tel / span)), False

    def linear(self, data_end: int, index_offsets: list[int], indexed: bool):
        """Walk the top-level records; without an index the chunks are read here. Returns the
        damaged regions ((start, end, what) with an index, plus the host times around them
        without) and whether the file's tail was lost (nothing readable after the damage)."""
        mm, cap = self.mm, self.cap
        parsers = {Opcode.CHANNEL: read_channel, Opcode.HEADER: read_header,
                   Opcode.METADATA: read_metadata, Opcode.SCHEMA: read_schema}
        pos = len(MAGIC)
        regions = []
        self.skipped = []  # (start, end, what) of records skipped whole
        tail_cut = False
        good = pos
        while pos < data_end:
            self.progress(pos)
            try:
                if pos + 9 > data_end:
                    raise _Bad(f"file ends inside a record header ({data_end - pos} stray bytes)")
                op, length = _REC_HEAD.unpack_from(mm, pos)
                if op not in _KNOWN_OPCODES or op == 0:
                    raise _Bad(f"unknown record opcode 0x{op:02x}")
                if pos + 9 + length > data_end:
                    raise _Bad("file ends in the middle of a record "
                               f"({pos + 9 + length - data_end} bytes missing)")
                if op == Opcode.CHUNK:
                    if not indexed:
                        _, data, _ = _read_chunk(mm, pos, data_end)
                        self.take_chunk(data)
                elif op in parsers:
                    try:
                        rec = parsers[op](mm[pos + 9:pos + 9 + length])
                    except Exception as exc:
                        # its framing is sound (opcode and length inside the file): only this
                        # record is lost, and what follows it is read on (no telemetry is in it)
                        self.skipped.append((pos, pos + 9 + length,
                                             f"unreadable {Opcode(op).name.lower()} record ({exc})"))
                        pos += 9 + length
                        good = pos
                        continue
                    if op == Opcode.CHANNEL:
                        self.add_channel(rec)
                    elif op == Opcode.SCHEMA:
                        cap.schemas.setdefault(rec.id, rec)
                    elif op == Opcode.HEADER:
                        cap.library = rec.library
                    elif rec.name == topics.METADATA_NAME:
                        cap.metadata = dict(rec.metadata)
                elif op in (Opcode.FOOTER, Opcode.DATA_END):
                    cap.closed = cap.closed or op == Opcode.FOOTER
                    pos += 9 + length
                    good = pos
                    break
                pos += 9 + length
                good = pos
            except _Bad as exc:
                t0 = self.raw_t[-1] if self.raw_t else 0
                nxt = self.resync(pos, data_end, index_offsets)
                if nxt is None:  # nothing readable after it: the tail is lost
                    tail_cut = True
                    regions.append((pos, data_end, str(exc), t0, 0) if not indexed
                                   else (pos, data_end, str(exc)))
                    break
                if not indexed:
                    self.holes.append(sum(len(p) for p in self.raw_parts))
                    t1 = self._first_time(nxt, data_end)
                    regions.append((pos, nxt, str(exc), t0, t1))
                else:
                    regions.append((pos, nxt, str(exc)))
                pos = nxt
        cap.stop_offset = good
        return regions, tail_cut

    def _first_time(self, pos: int, end: int) -> int:
        """message_start_time of the chunk at `pos` (0 if it is not a chunk)."""
        try:
            chunk, _, _ = _read_chunk(self.mm, pos, end)
            return int(chunk.message_start_time)
        except _Bad:
            return 0

    def resync(self, pos: int, end: int, index_offsets: list[int]) -> int | None:
        """The offset of the next readable record after the damage at `pos`: a chunk the
        index lists, or a byte position where a complete, CRC-checked chunk starts."""
        mm = self.mm
        best = None
        for off in index_offsets:
            if off > pos:
                best = off
                break
        limit = best if best is not None else end
        for mark in _CHUNK_MARKS:
            k = mm.find(mark, pos + 1 + _MARK_AT, limit + _MARK_AT)
            while k != -1:
                cand = k - _MARK_AT
                try:
                    _, data, _ = _read_chunk(mm, cand, end)
                    list(_records_in(data))
                    if best is None or cand < best:
                        best = cand
                        limit = cand
                    break
                except _Bad:
                    k = mm.find(mark, k + 1, limit + _MARK_AT)
        return best

    def finish(self) -> None:
        cap = self.cap
        parts = self.raw_parts
        starts, pos = [], 0
        for p in parts:
            starts.append(pos)
            pos += len(p)
        cap.raw = RawStream(data=b"".join(parts), t_ns_list=self.raw_t,
                            starts_list=starts, holes_list=sorted(self.holes))

        cap.messages = {self.by_id[i]: v for i, v in self.kept.items()}
        cap.counts = {self.by_id[i]: n for i, n in self.counts.items() if i in self.by_id}
        cap.link_events = [LinkEvent.from_json(d) for _, _, d in cap.messages.get(topics.LINK, [])]
