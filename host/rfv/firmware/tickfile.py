"""Recorded tick inputs: every call a board makes into the firmware core, in order.

A tick file is the exact sequence of C ABI calls (firmware/core/include/rfv/core_c_api.h,
RFV_CORE_API_VERSION 2) that a board made into one core, with their arguments and the bytes
it fed. Replaying it into a fresh core built for any target (the host library
build/host/librfv_core.so, or the Cortex-M7 image on QEMU mps2-an500, see
firmware/boards/mps2_an500/tick_runner.cpp) repeats the run: the core reads no clock, so the
same calls give the same output bytes. The simulated board (hil/) records its runs with
:class:`RecordingCore`; :func:`replay_host` replays a file into the host build;
``rfv.firmware.emulate`` replays it on the emulated Cortex-M7.

Format, version 1. All integers little-endian, no alignment anywhere (the ARM reader uses
memcpy). Header, 32 bytes then the configuration and the metadata::

    offset size
     0      8   magic  b"RFVTICK\\0"
     8      2   u16 format version (1)
    10      2   u16 header size H: offset of the first record (32 + 104 + meta length)
    12      4   u32 record section length in bytes
    16      4   u32 number of TICK records
    20      4   u32 CRC-32 (zlib/IEEE 802.3) of the record section
    24      2   u16 configuration length (104 = sizeof(rfv_config))
    26      2   u16 metadata length
    28      4   u32 RFV_CORE_API_VERSION the calls were recorded against (2)
    32    104   rfv_config, the bytes passed to rfv_core_create (little-endian, as in memory)
   128      m   metadata: UTF-8 JSON object (scenario, seed, source; ignored by the replayers)

Records follow at offset H, each an opcode byte and its arguments; one record is one call:

    op    call                                      arguments
    0x01  rfv_core_feed_ins(data, len)              u16 len, len bytes
    0x02  rfv_core_feed_radio(data, len)            u16 len, len bytes
    0x03  rfv_core_poll(now_us)                     u64 now_us
    0x04  rfv_core_tick(now_us, enc1, enc2, edges)  u64 now_us, u32 enc1_count, u32 enc2_count,
                                                    u8 has_edges (0: edges = NULL, 1: two
                                                    captures follow), then if 1:
                                                    u32 count1, u32 time_ns1, u32 count2,
                                                    u32 time_ns2
    0x05  rfv_core_take_radio_tx(out, max)          u16 max, u16 got (bytes the recording
                                                    run received; 0xFFFF = not recorded)
    0x06  rfv_core_take_ins_tx(out, max)            u16 max, u16 got (as above)
    0x07  rfv_core_cpu_sample(busy, period)         u32 busy_cycles, u32 period_cycles
    0x08  rfv_core_reset()                          none
    0x09  rfv_core_set_board_health(health)         44 bytes: rfv_board_health as in memory

A feed longer than 65535 bytes is written as several records (feeding in pieces is the same
call sequence for the core's queues). The output of a replay is the concatenation of the
bytes every TAKE_RADIO_TX returned (the radio stream) and likewise for TAKE_INS_TX (what the
core sent to the VN-100). ``got`` lets a replay check that it reproduces the recording.

CPU samples: a recording board's busy cycles are measurements of its own CPU (the simulated
board reports the host's, or none). A replayer in "recorded" mode passes them unchanged, so
Status.cpu_load is part of the byte-exact comparison; the emulator's "measured" mode replaces
them with its instruction counts (see docs/emulation.md).
"""

from __future__ import annotations

import json
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Union

from rfv.errors import RfvError

MAGIC = b"RFVTICK\x00"
VERSION = 1
CORE_API_VERSION = 2
CONFIG_SIZE = 104
HEADER = struct.Struct("<8sHHIIIHHI")  # 32 bytes, see the module docstring
assert HEADER.size == 32

OP_FEED_INS = 0x01
OP_FEED_RADIO = 0x02
OP_POLL = 0x03
OP_TICK = 0x04
OP_TAKE_RADIO_TX = 0x05
OP_TAKE_INS_TX = 0x06
OP_CPU_SAMPLE = 0x07
OP_RESET = 0x08
OP_BOARD_HEALTH = 0x09
BOARD_HEALTH_SIZE = 44

GOT_UNKNOWN = 0xFFFF
MAX_CHUNK = 0xFFFF

_U16 = struct.Struct("<H")
_U64 = struct.Struct("<Q")
_TICK = struct.Struct("<QIIB")
_EDGES = struct.Struct("<IIII")
_TAKE = struct.Struct("<HH")
_CPU = struct.Struct("<II")


@dataclass(frozen=True)
class FeedIns:
    data: bytes


@dataclass(frozen=True)
class FeedRadio:
    data: bytes


@dataclass(frozen=True)
class Poll:
    now_us: int


@dataclass(frozen=True)
class Tick:
    now_us: int
    enc1_count: int
    enc2_count: int
    edges: tuple[tuple[int, int], tuple[int, int]] | None = None  # ((count, time_ns) x 2)


@dataclass(frozen=True)
class TakeRadioTx:
    max: int
    got: int = GOT_UNKNOWN


@dataclass(frozen=True)
class TakeInsTx:
    max: int
    got: int = GOT_UNKNOWN


@dataclass(frozen=True)
class CpuSample:
    busy_cycles: int
    period_cycles: int


@dataclass(frozen=True)
class Reset:
    pass


@dataclass(frozen=True)
class BoardHealth:
    data: bytes  # rfv_board_health, 44 bytes


Record = Union[FeedIns, FeedRadio, Poll, Tick, TakeRadioTx, TakeInsTx, CpuSample, Reset, BoardHealth]


@dataclass
class TickFile:
    """A parsed tick file: the configuration bytes, the metadata and the call records."""

    config: bytes
    records: list[Record]
    meta: dict = field(default_factory=dict)
    version: int = VERSION

    @property
    def ticks(self) -> int:
        return sum(1 for r in self.records if isinstance(r, Tick))


def _config_bytes(config) -> bytes:
    """The 104 rfv_config bytes from bytes or a ctypes structure (anything bytes() accepts)."""
    raw = bytes(config)
    if len(raw) != CONFIG_SIZE:
        raise RfvError(f"configuration is {len(raw)} bytes, rfv_config is {CONFIG_SIZE}")
    return raw


def _u32(value: int, name: str) -> int:
    if not 0 <= int(value) <= 0xFFFFFFFF:
        raise RfvError(f"{name} = {value} is not a 32-bit unsigned value")
    return int(value)


class TickWriter:
    """Builds a tick file call by call; :meth:`save` (or ``with``) writes it.

    The methods are named after the C calls they record (see the module docstring).
    Encoder counts are the raw 32-bit counter values; negative Python ints are taken modulo
    2^32 (the counters wrap, the core uses wrapped differences).
    """

    def __init__(self, config, meta: dict | None = None, path: str | Path | None = None):
        self.config = _config_bytes(config)
        self.meta = dict(meta or {})
        self.path = Path(path) if path is not None else None
        self._body = bytearray()
        self._ticks = 0

    # -- the calls -------------------------------------------------------------------------
    def feed_ins(self, data: bytes) -> None:
        self._feed(OP_FEED_INS, data)

    def feed_radio(self, data: bytes) -> None:
        self._feed(OP_FEED_RADIO, data)

    def poll(self, now_us: int) -> None:
        self._body += bytes([OP_POLL]) + _U64.pack(int(now_us))

    def tick(self, now_us: int, enc1_count: int, enc2_count: int, edges=None) -> None:
        has = 0 if edges is None else 1
        self._body += bytes([OP_TICK]) + _TICK.pack(
            int(now_us), int(enc1_count) & 0xFFFFFFFF, int(enc2_count) & 0xFFFFFFFF, has
        )
        if edges is not None:
            (c1, t1), (c2, t2) = edges
            self._body += _EDGES.pack(
                int(c1) & 0xFFFFFFFF, int(t1) & 0xFFFFFFFF, int(c2) & 0xFFFFFFFF, int(t2) & 0xFFFFFFFF
            )
        self._ticks += 1

    def take_radio_tx(self, max_len: int, got: int = GOT_UNKNOWN) -> None:
        self._take(OP_TAKE_RADIO_TX, max_len, got)

    def take_ins_tx(self, max_len: int, got: int = GOT_UNKNOWN) -> None:
        self._take(OP_TAKE_INS_TX, max_len, got)

    def cpu_sample(self, busy_cycles: int, period_cycles: int) -> None:
        self._body += bytes([OP_CPU_SAMPLE]) + _CPU.pack(
            _u32(busy_cycles, "busy_cycles"), _u32(period_cycles, "period_cycles")
        )

    def reset(self) -> None:
        self._body += bytes([OP_RESET])

    def set_board_health(self, data: bytes) -> None:
        if len(data) != BOARD_HEALTH_SIZE:
            raise RfvError(f"board health is {BOARD_HEALTH_SIZE} bytes, not {len(data)}")
        self._body += bytes([OP_BOARD_HEALTH]) + bytes(data)

    # -- output ----------------------------------------------------------------------------
    @property
    def ticks(self) -> int:
        return self._ticks

    def to_bytes(self) -> bytes:
        meta = json.dumps(self.meta, sort_keys=True).encode("utf-8")
        if len(meta) > 0xFFFF:
            raise RfvError("tick-file metadata longer than 65535 bytes")
        header_size = HEADER.size + CONFIG_SIZE + len(meta)
        body = bytes(self._body)
        head = HEADER.pack(
            MAGIC, VERSION, header_size, len(body), self._ticks, zlib.crc32(body),
            CONFIG_SIZE, len(meta), CORE_API_VERSION,
        )
        return head + self.config + meta + body

    def save(self, path: str | Path | None = None) -> Path:
        target = Path(path) if path is not None else self.path
        if target is None:
            raise RfvError("no path to save the tick file to")
        data = self.to_bytes()
        tmp = target.with_name(target.name + ".part")
        with open(tmp, "wb") as fh:
            fh.write(data)
        tmp.replace(target)
        return target

    def __enter__(self) -> "TickWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None and self.path is not None:
            self.save()

    def _feed(self, op: int, data: bytes) -> None:
        data = bytes(data)
        for i in range(0, len(data), MAX_CHUNK):
            chunk = data[i : i + MAX_CHUNK]
            self._body += bytes([op]) + _U16.pack(len(chunk)) + chunk

    def _take(self, op: int, max_len: int, got: int) -> None:
        if not 0 <= int(max_len) <= MAX_CHUNK:
            raise RfvError(f"take of {max_len} bytes: at most {MAX_CHUNK} per call in a tick file")
        got = GOT_UNKNOWN if got is None else int(got)
        self._body += bytes([op]) + _TAKE.pack(int(max_len), got)


def parse(data: bytes, name: str = "tick file") -> TickFile:
    """Parses tick-file bytes; a malformed file raises RfvError with one line saying why."""
    if len(data) < HEADER.size:
        raise RfvError(f"{name}: too short for a tick-file header ({len(data)} bytes)")
    magic, version, header_size, body_len, n_ticks, crc, cfg_len, meta_len, api = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise RfvError(f"{name}: not a tick file (bad magic)")
    if version != VERSION:
        raise RfvError(f"{name}: tick-file version {version}, this reader knows {VERSION}")
    if api != CORE_API_VERSION:
        raise RfvError(f"{name}: recorded against core API {api}, this reader knows {CORE_API_VERSION}")
    if cfg_len != CONFIG_SIZE or header_size != HEADER.size + cfg_len + meta_len:
        raise RfvError(f"{name}: inconsistent header sizes")
    if len(data) != header_size + body_len:
        raise RfvError(f"{name}: {len(data)} bytes, header says {header_size + body_len} (truncated?)")
    config = bytes(data[HEADER.size : HEADER.size + cfg_len])
    try:
        meta = json.loads(bytes(data[HEADER.size + cfg_len : header_size]).decode("utf-8") or "{}")
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RfvError(f"{name}: metadata is not JSON ({exc})") from None
    body = memoryview(data)[header_size:]
    if zlib.crc32(body) != crc:
        raise RfvError(f"{name}: record section fails its CRC-32")
    records = list(_records(body, name))
    ticks = sum(1 for r in records if isinstance(r, Tick))
    if ticks != n_ticks:
        raise RfvError(f"{name}: header says {n_ticks} ticks, records hold {ticks}")
    return TickFile(config=config, records=records, meta=meta, version=version)


def _records(body: memoryview, name: str) -> Iterator[Record]:
    pos, end = 0, len(body)

    def need(n: int) -> None:
        if pos + n > end:
            raise RfvError(f"{name}: record at offset {pos} runs past the end")

    while pos < end:
        op = body[pos]
        pos += 1
        if op in (OP_FEED_INS, OP_FEED_RADIO):
            need(2)
            (n,) = _U16.unpack_from(body, pos)
            pos += 2
            need(n)
            chunk = bytes(body[pos : pos + n])
            pos += n
            yield FeedIns(chunk) if op == OP_FEED_INS else FeedRadio(chunk)
        elif op == OP_POLL:
            need(8)
            (now,) = _U64.unpack_from(body, pos)
            pos += 8
            yield Poll(now)
        elif op == OP_TICK:
            need(_TICK.size)
            now, e1, e2, has = _TICK.unpack_from(body, pos)
            pos += _TICK.size
            edges = None
            if has == 1:
                need(_EDGES.size)
                c1, t1, c2, t2 = _EDGES.unpack_from(body, pos)
                pos += _EDGES.size
                edges = ((c1, t1), (c2, t2))
            elif has != 0:
                raise RfvError(f"{name}: tick record at offset {pos} has has_edges = {has}")
            yield Tick(now, e1, e2, edges)
        elif op in (OP_TAKE_RADIO_TX, OP_TAKE_INS_TX):
            need(_TAKE.size)
            mx, got = _TAKE.unpack_from(body, pos)
            pos += _TAKE.size
            yield TakeRadioTx(mx, got) if op == OP_TAKE_RADIO_TX else TakeInsTx(mx, got)
        elif op == OP_CPU_SAMPLE:
            need(_CPU.size)
            busy, period = _CPU.unpack_from(body, pos)
            pos += _CPU.size
            yield CpuSample(busy, period)
        elif op == OP_RESET:
            yield Reset()
        elif op == OP_BOARD_HEALTH:
            need(BOARD_HEALTH_SIZE)
            yield BoardHealth(bytes(body[pos : pos + BOARD_HEALTH_SIZE]))
            pos += BOARD_HEALTH_SIZE
        else:
            raise RfvError(f"{name}: unknown record opcode 0x{op:02x} at offset {pos - 1}")


def read(path: str | Path) -> TickFile:
    """Reads and parses a tick file (RfvError if it is not a valid one)."""
    p = Path(path)
    return parse(p.read_bytes(), name=str(p))


def write(path: str | Path, tick_file: TickFile) -> Path:
    """Writes a TickFile (e.g. one built or edited in a test) back to disk."""
    w = TickWriter(tick_file.config, tick_file.meta)
    for r in tick_file.records:
        _apply_to_writer(w, r)
    return w.save(path)


def _apply_to_writer(w: TickWriter, r: Record) -> None:
    if isinstance(r, FeedIns):
        w.feed_ins(r.data)
    elif isinstance(r, FeedRadio):
        w.feed_radio(r.data)
    elif isinstance(r, Poll):
        w.poll(r.now_us)
    elif isinstance(r, Tick):
        w.tick(r.now_us, r.enc1_count, r.enc2_count, r.edges)
    elif isinstance(r, TakeRadioTx):
        w.take_radio_tx(r.max, r.got)
    elif isinstance(r, TakeInsTx):
        w.take_ins_tx(r.max, r.got)
    elif isinstance(r, CpuSample):
        w.cpu_sample(r.busy_cycles, r.period_cycles)
    elif isinstance(r, Reset):
        w.reset()
    elif isinstance(r, BoardHealth):
        w.set_board_health(r.data)
    else:  # pragma: no cover - the Record union is closed
        raise TypeError(r)


# FirmwareCore.take_*_tx() empties a queue with C calls of this many bytes until one returns
# less (host/rfv/firmware/core.py); RecordingCore records exactly those calls.
TAKE_CHUNK = 4096


class RecordingCore:
    """Wraps a ``rfv.firmware.core.FirmwareCore`` and records every call into a
    :class:`TickWriter`, so a board written against FirmwareCore records a tick file by
    wrapping its core::

        core = RecordingCore(FirmwareCore(cfg), TickWriter(cfg, meta={"scenario": name}))
        ...                       # drive it exactly like the FirmwareCore
        core.writer.save(path)

    Calls are forwarded unchanged and their results returned. A take is recorded as the C
    calls FirmwareCore makes (TAKE_CHUNK bytes each, until one returns less), with the byte
    counts the wrapped core returned; ``take_*_tx(max_len)`` (at most ``max_len`` bytes, as the
    simulated board's radio UART takes per period) likewise. Every other attribute (state(), config, ...) is the
    wrapped core's and is not recorded (it does not change the core).
    """

    def __init__(self, core, writer: TickWriter):
        self._core = core
        self.writer = writer

    def feed_ins(self, data: bytes) -> int:
        if data:  # FirmwareCore makes no C call for empty data
            self.writer.feed_ins(data)
        return self._core.feed_ins(data)

    def feed_radio(self, data: bytes) -> int:
        if data:
            self.writer.feed_radio(data)
        return self._core.feed_radio(data)

    def poll(self, now_us: int) -> None:
        self.writer.poll(now_us)
        self._core.poll(now_us)

    def tick(self, now_us: int, enc1: int, enc2: int, edges=None) -> None:
        if edges is not None:
            edges = tuple((int(c), int(t)) for c, t in edges)
        self.writer.tick(now_us, enc1, enc2, edges)
        self._core.tick(now_us, enc1, enc2, edges=edges)

    def take_radio_tx(self, max_len: int | None = None) -> bytes:
        out = self._core.take_radio_tx(max_len)
        self._record_take(self.writer.take_radio_tx, max_len, len(out))
        return out

    def take_ins_tx(self, max_len: int | None = None) -> bytes:
        out = self._core.take_ins_tx(max_len)
        self._record_take(self.writer.take_ins_tx, max_len, len(out))
        return out

    def cpu_sample(self, busy_cycles: int, period_cycles: int) -> None:
        self.writer.cpu_sample(busy_cycles, period_cycles)
        self._core.cpu_sample(busy_cycles, period_cycles)

    def reset(self) -> None:
        self.writer.reset()
        self._core.reset()

    def set_board_health(self, **fields) -> None:
        import ctypes

        from rfv.firmware.core import BoardHealth as Health

        h = Health(**fields)
        self.writer.set_board_health(ctypes.string_at(ctypes.addressof(h), BOARD_HEALTH_SIZE))
        self._core.set_board_health(**fields)

    def __getattr__(self, name):
        return getattr(self._core, name)

    @staticmethod
    def _record_take(record, max_len: int | None, n: int) -> None:
        from rfv.firmware.core import FirmwareCore

        for ask, got in FirmwareCore.take_calls(max_len, n):
            record(ask, got)


STM32_CYCLES_PER_US = 216  # STM32F767 at 216 MHz: 432,000 cycles per 2 ms period


@dataclass
class ReplayResult:
    """What a replay produced: the radio stream, the bytes sent to the VN-100, the final
    core state (``rfv_state`` as a dict), and how many TAKE records returned a different byte
    count than in the recording (0 when the replay reproduces the recording)."""

    radio: bytes
    ins_tx: bytes
    ticks: int
    state: dict
    take_mismatches: int = 0
    states: bytes | None = None  # with states=True: rfv_state (216 bytes) after every tick


def replay_host(tick_file: TickFile | str | Path, cpu_costs=None, library=None,
                states: bool = False) -> ReplayResult:
    """Replays a tick file into a fresh core of the host build (build/host/librfv_core.so).

    Every record becomes the same C call, through the ctypes signatures of
    ``rfv.firmware.core.load_library`` (a take with the recorded ``max``, which
    FirmwareCore.take_*_tx() does not expose). ``cpu_costs``: None replays the recorded
    CPU_SAMPLE records; a sequence of busy cycles per tick (e.g. the emulator's measured
    instruction counts) skips them and calls ``rfv_core_cpu_sample(cpu_costs[k],
    period_us * 216)`` after tick k, exactly as the mps2-an500 runner does in measured mode.
    ``states=True`` also returns the rfv_state bytes after every tick (as the runner's UART3).
    """
    import ctypes

    from rfv.firmware import core as fw

    tf = tick_file if isinstance(tick_file, TickFile) else read(tick_file)
    lib = fw.load_library(library)
    cfg = fw.Config.from_buffer_copy(tf.config)
    err = lib.rfv_config_check(ctypes.byref(cfg))
    if err:
        raise RfvError(f"tick file configuration rejected by the core: {err.decode()}")
    period_cycles = cfg.period_us * STM32_CYCLES_PER_US
    st = fw.State()
    snapshots = bytearray() if states else None
    costs = None if cpu_costs is None else [int(c) for c in cpu_costs]
    if costs is not None and len(costs) != tf.ticks:
        raise RfvError(f"{len(costs)} CPU costs for {tf.ticks} ticks")
    h = lib.rfv_core_create(ctypes.byref(cfg))
    if not h:
        raise RfvError("rfv_core_create failed")
    buf = (ctypes.c_uint8 * MAX_CHUNK)()
    edges = (fw.EdgeCapture * 2)()
    radio, ins_tx = bytearray(), bytearray()
    ticks = mismatches = 0
    try:
        for r in tf.records:
            if isinstance(r, Tick):
                ptr = None
                if r.edges is not None:
                    for i, (c, t) in enumerate(r.edges):
                        edges[i].count, edges[i].time_ns = c, t
                    ptr = edges
                lib.rfv_core_tick(h, r.now_us, r.enc1_count, r.enc2_count, ptr)
                if costs is not None:
                    lib.rfv_core_cpu_sample(h, costs[ticks], period_cycles)
                if snapshots is not None:
                    lib.rfv_core_get_state(h, ctypes.byref(st))
                    snapshots += bytes(st)
                ticks += 1
            elif isinstance(r, (FeedIns, FeedRadio)):
                fn = lib.rfv_core_feed_ins if isinstance(r, FeedIns) else lib.rfv_core_feed_radio
                if r.data:
                    arr = (ctypes.c_uint8 * len(r.data)).from_buffer_copy(r.data)
                    fn(h, arr, len(r.data))
                else:
                    fn(h, buf, 0)
            elif isinstance(r, Poll):
                lib.rfv_core_poll(h, r.now_us)
            elif isinstance(r, (TakeRadioTx, TakeInsTx)):
                is_radio = isinstance(r, TakeRadioTx)
                fn = lib.rfv_core_take_radio_tx if is_radio else lib.rfv_core_take_ins_tx
                n = int(fn(h, buf, r.max))
                (radio if is_radio else ins_tx).extend(bytes(buf[:n]))
                if r.got != GOT_UNKNOWN and r.got != n:
                    mismatches += 1
            elif isinstance(r, CpuSample):
                if costs is None:
                    lib.rfv_core_cpu_sample(h, r.busy_cycles, r.period_cycles)
            elif isinstance(r, Reset):
                lib.rfv_core_reset(h)
            elif isinstance(r, BoardHealth):
                bh = fw.BoardHealth.from_buffer_copy(r.data)
                lib.rfv_core_set_board_health(h, ctypes.byref(bh))
        lib.rfv_core_get_state(h, ctypes.byref(st))
        state = {name: getattr(st, name) for name, _ in fw.State._fields_}
    finally:
        lib.rfv_core_destroy(h)
    return ReplayResult(bytes(radio), bytes(ins_tx), ticks, state, mismatches,
                        None if snapshots is None else bytes(snapshots))
