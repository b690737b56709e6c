"""ctypes binding of the firmware core's C ABI (firmware/core/include/rfv/core_c_api.h).

    from rfv.firmware.core import FirmwareCore
    core = FirmwareCore()                      # default configuration
    core.feed_ins(vn100_bytes); core.tick(now_us, enc1, enc2, edges=((c1, t1_ns), (c2, t2_ns)))
    out = core.take_radio_tx(46)               # at most 46 bytes (one period of a 230400-baud UART)
    out = core.take_radio_tx()                 # protocol frames
    st = core.state()                          # dict: estimates (SI) and counters

The structs below mirror the header field by field (the header is the source of truth; the
sizes are checked against it at load time through the library's own static asserts: rfv_config is
104 bytes, rfv_state 216, rfv_link_state 32).
"""

from __future__ import annotations

import ctypes
import functools
import struct
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from rfv.errors import RfvError

API_VERSION = 2


class Config(ctypes.Structure):
    _fields_ = [
        ("period_us", ctypes.c_uint32),
        ("enc_cpr", ctypes.c_uint16),
        ("enc1_dir", ctypes.c_int8),
        ("enc2_dir", ctypes.c_int8),
        ("wheel_radius", ctypes.c_float),
        ("half_track", ctypes.c_float),
        ("mount", ctypes.c_float * 9),
        ("ins_baud", ctypes.c_uint32),
        ("radio_baud", ctypes.c_uint32),
        ("ins_rate_div", ctypes.c_uint16),
        ("xbee_mode", ctypes.c_uint8),
        ("xbee_samples_per_frame", ctypes.c_uint8),
        ("xbee_dest_addr", ctypes.c_uint64),
        ("contact_threshold", ctypes.c_float),
        ("contact_hysteresis", ctypes.c_float),
        ("max_wheel_rate", ctypes.c_float),
        ("contact_debounce", ctypes.c_uint16),
        ("stream_at_boot", ctypes.c_uint8),
        ("reserved", ctypes.c_uint8),
        ("ins_reply_timeout_ms", ctypes.c_uint16),
        ("ins_max_retries", ctypes.c_uint16),
        ("rate_window_max_us", ctypes.c_uint32),
        ("link_rf_payload", ctypes.c_uint16),
        ("link_max_decimation", ctypes.c_uint8),
        ("xbee_tx_status", ctypes.c_uint8),
        ("link_max_age_ms", ctypes.c_uint16),
        ("link_probe_ms", ctypes.c_uint16),
    ]

    def to_dict(self) -> dict:
        d = {name: getattr(self, name) for name, _ in self._fields_}
        d["mount"] = [float(v) for v in self.mount]
        return d


class BoardHealth(ctypes.Structure):
    """rfv_board_health of core_c_api.h: the board's part of the Health message."""

    _fields_ = [("reset_flags", ctypes.c_uint8), ("fault_kind", ctypes.c_uint8),
                ("clock_source", ctypes.c_uint8), ("reserved", ctypes.c_uint8),
                *[(n, ctypes.c_uint32) for n in (
                    "fault_cfsr", "fault_hfsr", "fault_addr", "fault_pc", "fault_lr", "uart_overruns",
                    "ring_overflows", "missed_ticks", "dma_errors", "edge_rate_limited")]]


assert ctypes.sizeof(BoardHealth) == 44


class EdgeCapture(ctypes.Structure):
    _fields_ = [("count", ctypes.c_uint32), ("time_ns", ctypes.c_uint32)]


class BoardPeriodIO(ctypes.Structure):
    """rfv_board_period_io of firmware/boards/hosted/board_period.h (pointers as addresses)."""

    _fields_ = [("ins", ctypes.c_char_p), ("ends", ctypes.c_void_p), ("poll_us", ctypes.c_void_p),
                ("n_chunks", ctypes.c_size_t), ("radio_in", ctypes.c_char_p), ("radio_len", ctypes.c_size_t),
                ("now_us", ctypes.c_uint64), ("enc1_count", ctypes.c_uint32), ("enc2_count", ctypes.c_uint32),
                ("edges", ctypes.c_void_p), ("ins_out", ctypes.c_void_p), ("ins_max", ctypes.c_size_t),
                ("radio_out", ctypes.c_void_p), ("radio_max", ctypes.c_size_t), ("ins_n", ctypes.c_size_t),
                ("radio_n", ctypes.c_size_t)]


class BoardRun(ctypes.Structure):
    """rfv_board_run of firmware/boards/hosted/board_period.h (rfv_board_periods)."""

    _fields_ = [("radio_credit", ctypes.c_double), ("radio_bytes_per_period", ctypes.c_double),
                ("ins_baud", ctypes.c_uint32), ("fault_clear", ctypes.c_uint8),
                ("stop", ctypes.c_uint8), ("stop_after_radio", ctypes.c_uint8), ("reserved", ctypes.c_uint8)]


assert ctypes.sizeof(BoardRun) == 24

#: rfv_board_period_io as a numpy record (x86-64 / aarch64 layout, checked against BoardPeriodIO),
#: so a run of periods is filled column by column
PERIOD_IO_DTYPE = np.dtype({
    "names": ["ins", "ends", "poll_us", "n_chunks", "radio_in", "radio_len", "now_us", "enc1_count", "enc2_count",
              "edges", "ins_out", "ins_max", "radio_out", "radio_max", "ins_n", "radio_n"],
    "formats": ["u8", "u8", "u8", "u8", "u8", "u8", "u8", "u4", "u4", "u8", "u8", "u8", "u8", "u8", "u8", "u8"],
    "offsets": [getattr(BoardPeriodIO, n).offset for n, _ in BoardPeriodIO._fields_],
    "itemsize": ctypes.sizeof(BoardPeriodIO)})


class State(ctypes.Structure):
    _fields_ = [
        ("last_tick_us", ctypes.c_uint64),
        ("last_ins_us", ctypes.c_uint64),
        *[(n, ctypes.c_double) for n in (
            "sigma", "gamma", "alpha", "wx", "wy", "wz", "sigma_dot", "alpha_dot", "gamma_dot",
            "theta1", "theta2", "theta1_dot", "theta2_dot", "yF_dot", "sigma_dot_odom",
            "ins_time_startup")],
        *[(n, ctypes.c_uint32) for n in (
            "ticks", "telemetry_sent", "status_sent", "acks_sent", "ins_packets", "ins_crc_errors",
            "ins_stale", "ins_config_retries", "ins_rx_overflows", "encoder_glitches",
            "host_rx_errors", "commands", "tx_drops", "saturations", "late_ticks", "config_hash")],
        ("cpu_load_e4", ctypes.c_uint16),
        ("cpu_load_max_e4", ctypes.c_uint16),
        ("ins_state", ctypes.c_uint8),
        ("streaming", ctypes.c_uint8),
        ("flags", ctypes.c_uint8),
        ("ins_config_step", ctypes.c_uint8),
    ]


class ControlOutputs(ctypes.Structure):
    """rfv_control_outputs of core_c_api.h (the closed loop after the last tick)."""

    _fields_ = [
        ("ref", ctypes.c_double * 8),
        ("demand", ctypes.c_double * 4),
        ("achieved", ctypes.c_double * 4),
        ("thrust", ctypes.c_double * 4),
        ("s", ctypes.c_double * 3),
        ("gain", ctypes.c_double * 3),
        ("pwm_us", ctypes.c_uint16 * 4),
        ("arm_state", ctypes.c_uint8),
        ("disarm_cause", ctypes.c_uint8),
        ("arm_refusal", ctypes.c_uint8),
        ("arm_token", ctypes.c_uint8),
        ("saturation", ctypes.c_uint8),
        ("mode", ctypes.c_uint8),
        ("control_status_sent", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
    ]

    def to_dict(self) -> dict:
        return {name: (list(v) if isinstance(v, ctypes.Array) else v)
                for name, v in ((n, getattr(self, n)) for n, _ in self._fields_)}



class LinkState(ctypes.Structure):
    """rfv_link_state: the telemetry link's counters (core_c_api.h)."""

    _fields_ = [*[(n, ctypes.c_uint32) for n in (
        "samples_taken", "samples_not_sent", "samples_queued", "samples_dropped", "samples_sent",
        "tx_status_ok", "tx_status_failed")],
        ("queue_bytes", ctypes.c_uint16), ("decimation", ctypes.c_uint8), ("batch_pending", ctypes.c_uint8)]


assert ctypes.sizeof(Config) == 104 and ctypes.sizeof(State) == 216 and ctypes.sizeof(LinkState) == 32 and ctypes.sizeof(ControlOutputs) == 232

# Serialisation of rfv_config hashed by the firmware (FNV-1a 32, little-endian, field order).
CONFIG_STRUCT = struct.Struct("<IHbbff9fIIHBBQfffHBBHHIHBBHH")
assert CONFIG_STRUCT.size == 104


def config_bytes(cfg: Config | Mapping) -> bytes:
    """The 104 bytes the firmware hashes, built from the field values (independently of ctypes)."""
    d = cfg.to_dict() if isinstance(cfg, Config) else dict(cfg)
    return CONFIG_STRUCT.pack(
        d["period_us"], d["enc_cpr"], d["enc1_dir"], d["enc2_dir"], d["wheel_radius"],
        d["half_track"], *d["mount"], d["ins_baud"], d["radio_baud"], d["ins_rate_div"],
        d["xbee_mode"], d["xbee_samples_per_frame"], d["xbee_dest_addr"], d["contact_threshold"],
        d["contact_hysteresis"], d["max_wheel_rate"], d["contact_debounce"], d["stream_at_boot"],
        d["reserved"], d["ins_reply_timeout_ms"], d["ins_max_retries"], d["rate_window_max_us"],
        d["link_rf_payload"], d["link_max_decimation"], d["xbee_tx_status"], d["link_max_age_ms"],
        d["link_probe_ms"])


def fnv1a32(data: bytes) -> int:
    h = 0x811C9DC5
    for b in data:
        h = ((h ^ b) * 0x01000193) & 0xFFFFFFFF
    return h


_lib = None


def load_library(path: Path | None = None) -> ctypes.CDLL:
    """The shared library (built on demand by rfv.firmware.build.ensure_host_library)."""
    global _lib
    if _lib is not None and path is None:
        return _lib
    if path is None:
        from rfv.firmware.build import ensure_host_library
        path = ensure_host_library()
    lib = ctypes.CDLL(str(path))
    P = ctypes.c_void_p
    u8p = ctypes.POINTER(ctypes.c_uint8)
    sigs = {
        "rfv_core_api_version": (ctypes.c_uint32, []),
        "rfv_config_default": (None, [ctypes.POINTER(Config)]),
        "rfv_config_check": (ctypes.c_char_p, [ctypes.POINTER(Config)]),
        "rfv_config_hash": (ctypes.c_uint32, [ctypes.POINTER(Config)]),
        "rfv_core_create": (P, [ctypes.POINTER(Config)]),
        "rfv_core_destroy": (None, [P]),
        "rfv_core_reset": (None, [P]),
        "rfv_core_get_config": (None, [P, ctypes.POINTER(Config)]),
        "rfv_core_feed_ins": (ctypes.c_size_t, [P, u8p, ctypes.c_size_t]),
        "rfv_core_take_ins_tx": (ctypes.c_size_t, [P, u8p, ctypes.c_size_t]),
        "rfv_core_feed_radio": (ctypes.c_size_t, [P, u8p, ctypes.c_size_t]),
        "rfv_core_take_radio_tx": (ctypes.c_size_t, [P, u8p, ctypes.c_size_t]),
        "rfv_core_poll": (None, [P, ctypes.c_uint64]),
        "rfv_core_tick": (None, [P, ctypes.c_uint64, ctypes.c_uint32, ctypes.c_uint32,
                                 ctypes.POINTER(EdgeCapture)]),
        "rfv_core_cpu_sample": (None, [P, ctypes.c_uint32, ctypes.c_uint32]),
        "rfv_core_get_state": (None, [P, ctypes.POINTER(State)]),
        "rfv_core_get_control": (None, [P, ctypes.POINTER(ControlOutputs)]),
        "rfv_core_set_control_mode": (None, [P, ctypes.c_uint8]),
        "rfv_control_flat_inputs": (None, [ctypes.POINTER(ctypes.c_double), ctypes.c_double,
                                           ctypes.POINTER(ctypes.c_double)]),
        "rfv_control_allocate": (ctypes.c_uint8, [ctypes.POINTER(ctypes.c_double), ctypes.c_double,
                                                  ctypes.POINTER(ctypes.c_double)]),
        "rfv_core_get_link_state": (None, [P, ctypes.POINTER(LinkState)]),
        "rfv_core_set_board_health": (None, [P, ctypes.POINTER(BoardHealth)]),
        "rfv_core_ins_uart_baud": (ctypes.c_uint32, [P]),
        "rfv_core_take_fault_clear": (ctypes.c_int, [P]),
    }
    for name, (res, args) in sigs.items():
        fn = getattr(lib, name)
        fn.restype = res
        fn.argtypes = args
    if lib.rfv_core_api_version() != API_VERSION:
        raise RfvError(f"{path}: C ABI version {lib.rfv_core_api_version()}, binding expects {API_VERSION}")
    if path is not None and _lib is None:
        _lib = lib
    return lib


def default_config() -> Config:
    cfg = Config()
    load_library().rfv_config_default(ctypes.byref(cfg))
    return cfg


def make_config(**overrides) -> Config:
    """Default configuration with fields replaced (mount as 9 numbers, row-major M = C_SB)."""
    cfg = default_config()
    for k, v in overrides.items():
        if k == "mount":
            vals = [float(x) for row in v for x in (row if isinstance(row, (list, tuple)) else [row])]
            if len(vals) != 9:
                raise RfvError("mount needs 9 numbers (3x3, row-major)")
            cfg.mount[:] = vals
        elif not hasattr(cfg, k):
            raise RfvError(f"unknown firmware configuration field {k!r}")
        else:
            setattr(cfg, k, v)
    return cfg


def config_hash(cfg: Config) -> int:
    return int(load_library().rfv_config_hash(ctypes.byref(cfg)))


class FirmwareCore:
    """One firmware core instance in this process (see core_c_api.h for the call semantics).

    Every method is one C call (or, for the takes, a few), cheap enough for the simulated
    board's 2 ms loop: feeds pass ``bytes`` straight as ``const uint8_t*`` (no copy), ``poll`` is
    bound to the C function, takes read the core's queue into one reused buffer."""

    TAKE_CHUNK = 4096  # bytes asked of the C take per call (tickfile.RecordingCore records these)
    PERIOD_CHUNKS = 16  # VN-100 chunks one period() call takes (more: separate calls)

    def __init__(self, config: Config | None = None, **overrides):
        self._lib = lib = load_library()
        cfg = config if config is not None else make_config(**overrides)
        err = lib.rfv_config_check(ctypes.byref(cfg))
        if err:
            raise RfvError(f"bad firmware configuration: {err.decode()}")
        self._h = lib.rfv_core_create(ctypes.byref(cfg))
        if not self._h:
            raise RfvError("rfv_core_create failed")
        self._buf = (ctypes.c_uint8 * self.TAKE_CHUNK)()
        self._edges = (EdgeCapture * 2)()
        # own foreign-function objects taking bytes as char* (no copy); the library's shared
        # signatures (load_library) are left as they are for other callers
        feed = ctypes.CFUNCTYPE(ctypes.c_size_t, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t)
        self._feed_ins = feed(("rfv_core_feed_ins", lib))
        self._feed_radio = feed(("rfv_core_feed_radio", lib))
        self._tick = lib.rfv_core_tick
        self._take_radio = lib.rfv_core_take_radio_tx
        self._take_ins = lib.rfv_core_take_ins_tx
        # poll(now_us): straight to rfv_core_poll (now_us an int, microseconds)
        self.poll = functools.partial(lib.rfv_core_poll, self._h)
        # rfv_board_period (firmware/boards/hosted/board_period.h): one board period in one call
        self._period = ctypes.CFUNCTYPE(ctypes.c_size_t, ctypes.c_void_p, ctypes.POINTER(BoardPeriodIO))(
            ("rfv_board_period", lib))
        self._ends = (ctypes.c_size_t * self.PERIOD_CHUNKS)()
        self._polls = (ctypes.c_uint64 * self.PERIOD_CHUNKS)()
        self._ins_buf = (ctypes.c_uint8 * self.TAKE_CHUNK)()
        io = self._io = BoardPeriodIO()
        io.ends, io.poll_us = ctypes.addressof(self._ends), ctypes.addressof(self._polls)
        io.ins_out, io.ins_max = ctypes.addressof(self._ins_buf), self.TAKE_CHUNK
        io.radio_out = ctypes.addressof(self._buf)
        self._io_ptr = ctypes.pointer(io)
        self._edges_addr = ctypes.addressof(self._edges)
        self._periods = ctypes.CFUNCTYPE(ctypes.c_size_t, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                         ctypes.POINTER(BoardRun))(("rfv_board_periods", lib))
        self._run = BoardRun()
        self._run_ptr = ctypes.pointer(self._run)
        self._ctl = ControlOutputs()
        self._ctl_ptr = ctypes.pointer(self._ctl)
        self._get_control = lib.rfv_core_get_control

    def close(self) -> None:
        if getattr(self, "_h", None):
            self._lib.rfv_core_destroy(self._h)
            self._h = None
            self.poll = None

    def __del__(self):
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def config(self) -> Config:
        cfg = Config()
        self._lib.rfv_core_get_config(self._h, ctypes.byref(cfg))
        return cfg

    def reset(self) -> None:
        self._lib.rfv_core_reset(self._h)

    def _take(self, fn, max_len: int | None) -> bytes:
        """C takes of TAKE_CHUNK bytes (or what is left of ``max_len``) until one returns less
        than asked or ``max_len`` bytes were taken."""
        buf, h, chunk = self._buf, self._h, self.TAKE_CHUNK
        if max_len is not None and max_len <= chunk:  # the board's per-period case: one call
            if max_len <= 0:
                return b""
            n = fn(h, buf, max_len)
            return ctypes.string_at(buf, n) if n else b""
        out = bytearray()
        left = max_len
        while True:
            ask = chunk if left is None else min(chunk, left)
            n = fn(h, buf, ask)
            out += ctypes.string_at(buf, n)
            if left is not None:
                left -= n
            if n < ask or left == 0:
                return bytes(out)

    @staticmethod
    def take_calls(max_len: int | None, got: int) -> list[tuple[int, int]]:
        """The C take calls (asked, returned) that ``take_*_tx(max_len)`` made when it returned
        ``got`` bytes (for recorders; mirrors ``_take``)."""
        chunk = FirmwareCore.TAKE_CHUNK
        if max_len is not None and max_len <= 0:
            return []
        calls = []
        left = max_len
        while True:
            ask = chunk if left is None else min(chunk, left)
            n = min(got, ask)
            calls.append((ask, n))
            got -= n
            if left is not None:
                left -= n
            if n < ask or left == 0:
                return calls

    def feed_ins(self, data: bytes) -> int:
        """Bytes received from the VN-100 UART; returns how many the core's queue took."""
        if not data:
            return 0
        return self._feed_ins(self._h, data if type(data) is bytes else bytes(data), len(data))

    def feed_radio(self, data: bytes) -> int:
        """Bytes received from the radio UART; returns how many the core's queue took."""
        if not data:
            return 0
        return self._feed_radio(self._h, data if type(data) is bytes else bytes(data), len(data))

    def take_ins_tx(self, max_len: int | None = None) -> bytes:
        """Bytes the core sends to the VN-100: all queued, or at most ``max_len``."""
        return self._take(self._take_ins, max_len)

    def take_radio_tx(self, max_len: int | None = None) -> bytes:
        """Bytes the core sends to the radio: all queued, or at most ``max_len`` (what a UART
        can transmit in the time available; the rest stays queued in the core)."""
        return self._take(self._take_radio, max_len)

    def tick(self, now_us: int, enc1: int, enc2: int,
             edges: Iterable[tuple[int, int]] | None = None) -> None:
        """One period. edges: ((count1, time1_ns), (count2, time2_ns)) or None (no capture)."""
        # counts and times are taken modulo 2^32 (ctypes reduces ints into uint32 fields and
        # arguments), as the 32-bit timer counters wrap
        if edges is None:
            self._tick(self._h, now_us, enc1, enc2, None)
            return
        e = self._edges
        (e[0].count, e[0].time_ns), (e[1].count, e[1].time_ns) = edges
        self._tick(self._h, now_us, enc1, enc2, e)

    def period(self, chunks, radio_in: bytes, now_us: int, enc1: int, enc2: int, edges,
               radio_max: int) -> tuple[bytes, bytes]:
        """One simulated-board period in one C call (rfv_board_period, board_period.h), the same
        as, in this order: ``feed_ins(data); poll(poll_us)`` for each ``(poll_us, data)`` of
        ``chunks``; ``feed_radio(radio_in)`` (if not empty); ``tick(now_us, enc1, enc2, edges)``;
        ``take_ins_tx()``; ``take_radio_tx(radio_max)`` (if radio_max > 0).
        Returns (bytes for the VN-100, bytes for the radio)."""
        n = len(chunks)
        if n > self.PERIOD_CHUNKS:
            for poll_us, data in chunks:
                self.feed_ins(data)
                self.poll(poll_us)
            if radio_in:
                self.feed_radio(radio_in)
            self.tick(now_us, enc1, enc2, edges)
            return self.take_ins_tx(), self.take_radio_tx(radio_max)
        if n == 1:
            self._polls[0], ins = chunks[0]
            self._ends[0] = len(ins)
        elif n:
            ends, polls, end = self._ends, self._polls, 0
            for i, (poll_us, data) in enumerate(chunks):
                end += len(data)
                ends[i] = end
                polls[i] = poll_us
            ins = b"".join([c[1] for c in chunks])
        else:
            ins = None
        io = self._io
        io.ins, io.n_chunks = ins, n
        io.radio_in, io.radio_len = radio_in or None, len(radio_in)
        io.now_us, io.enc1_count, io.enc2_count = now_us, enc1 & 0xFFFFFFFF, enc2 & 0xFFFFFFFF
        if edges is None:
            io.edges = None
        else:
            e = self._edges
            (e[0].count, e[0].time_ns), (e[1].count, e[1].time_ns) = edges
            io.edges = self._edges_addr
        io.radio_max = max(0, min(radio_max, self.TAKE_CHUNK))
        m = self._period(self._h, self._io_ptr)
        buf, ins_buf = self._buf, self._ins_buf
        k = io.ins_n
        ins_tx = ctypes.string_at(ins_buf, k) if k else b""
        if k == self.TAKE_CHUNK:  # more queued: the rest as take_ins_tx() would take it
            ins_tx += self.take_ins_tx()
        radio_tx = ctypes.string_at(buf, m) if m else b""
        if m == self.TAKE_CHUNK and radio_max > m:  # as take_radio_tx(radio_max) would go on
            radio_tx += self.take_radio_tx(radio_max - m)
        return ins_tx, radio_tx

    def periods(self, io: np.ndarray, credit: float, bytes_per_period: float, ins_baud: int,
                stop_after_radio: bool = False) -> tuple[int, BoardRun]:
        """Periods ``io`` (an array of PERIOD_IO_DTYPE, filled by the caller with the addresses of
        arrays it keeps alive) in one C call (rfv_board_periods, board_period.h): the radio UART's
        credit ``credit`` [bytes] grows by ``bytes_per_period`` a period and sizes each take;
        ``ins_baud``: the VN-100 UART's baud now; ``stop_after_radio``: stop after a period that
        sent radio bytes. Returns (periods run, the BoardRun after them:
        radio_credit, stop, fault_clear, ins_baud); io's radio_max, ins_n and radio_n are set."""
        r = self._run
        r.radio_credit, r.radio_bytes_per_period = credit, bytes_per_period
        r.ins_baud = ins_baud
        r.stop_after_radio = 1 if stop_after_radio else 0
        k = self._periods(self._h, io.ctypes.data, len(io), self._run_ptr)
        return k, r

    def cpu_sample(self, busy_cycles: int, period_cycles: int) -> None:
        self._lib.rfv_core_cpu_sample(self._h, int(busy_cycles), int(period_cycles))

    def control(self) -> ControlOutputs:
        """The control loop after the last tick (ESC pulses, arming state, controller output)."""
        out = self._ctl
        self._get_control(self._h, self._ctl_ptr)
        return out

    def set_control_mode(self, mode: int) -> None:
        """0 sliding mode (default), 1 PD baseline."""
        self._lib.rfv_core_set_control_mode(self._h, int(mode))

    def link_state(self) -> dict:
        """rfv_link_state: what became of the telemetry samples (see core_c_api.h)."""
        st = LinkState()
        self._lib.rfv_core_get_link_state(self._h, ctypes.byref(st))
        return {name: getattr(st, name) for name, _ in LinkState._fields_}
    def set_board_health(self, **fields) -> None:
        """The board's part of the Health message (BoardHealth field names; others stay 0)."""
        h = BoardHealth(**fields)
        self._lib.rfv_core_set_board_health(self._h, ctypes.byref(h))

    def ins_uart_baud(self) -> int:
        """Baud the board must run the VN-100 UART at now (the boot's baud search)."""
        return int(self._lib.rfv_core_ins_uart_baud(self._h))

    def take_fault_clear(self) -> bool:
        """True once after CLEAR_FAULT_RECORD (the board then erases its fault record)."""
        return bool(self._lib.rfv_core_take_fault_clear(self._h))

    def state(self) -> dict:
        st = State()
        self._lib.rfv_core_get_state(self._h, ctypes.byref(st))
        return {name: getattr(st, name) for name, _ in State._fields_}


def firmware_flat_inputs(sigma: float, sigma_d: float, sigma_dd: float, alpha: float, alpha_d: float,
                         alpha_dd: float, yF_d: float, yF_dd: float, FzB: float = 0.0) -> tuple[float, float, float]:
    """The firmware's Eq. 57 (rfv_control_flat_inputs): (MzF, MxF, FyF), as rfv.model.flatness.flat_inputs."""
    lib = load_library()
    a = (ctypes.c_double * 8)(sigma, sigma_d, sigma_dd, alpha, alpha_d, alpha_dd, yF_d, yF_dd)
    out = (ctypes.c_double * 3)()
    lib.rfv_control_flat_inputs(a, FzB, out)
    return out[0], out[1], out[2]


def firmware_allocate(wrench, thrust_cap: float) -> tuple[list[float], int]:
    """The firmware's allocation (rfv_control_allocate): ([T1..T4] N, ControlSaturation bits)."""
    lib = load_library()
    w = (ctypes.c_double * 4)(*wrench)
    out = (ctypes.c_double * 4)()
    bits = lib.rfv_control_allocate(w, thrust_cap, out)
    return list(out), int(bits)
