"""The simulated board: physics (rfv.sil.plant), simulated sensors (rfv.sil.sensors), the real firmware
core (host build of firmware/core via rfv.firmware.core.FirmwareCore) and the XBee pair
(rfv.sil.radio), advanced one 2 ms period at a time.

Per period [t_{n-1}, t_n] (board time, s; the core sees now_us and edge stamps from the board's
cycle counter, rfv.sil.sensors.timing: quantised, with interrupt latencies):

1. the plant integrates the period in RK4 sub-steps (truth at the sub-step nodes);
2. the VN-100 produces what it transmits in the period; every chunk is fed to the core when its
   last byte has arrived (``feed_ins`` then ``poll(now_us)`` at that instant, so the core stamps
   samples with their real arrival time); what the core sends to the VN-100 goes back to it;
3. host bytes received from the port go through the XBee pair to ``feed_radio``;
4. the encoders are latched at t_n (counter and edge capture) and ``tick(now_us, ...)`` runs;
5. the radio UART takes at most ``radio_baud / 10 * period`` bytes per period from the core's TX
   queue (the rest waits, as in the UART's DMA queue), through the XBee pair to the port. With
   a real radio profile (``radio``, rfv.sil.air) and ``honour_cts`` the UART also stops where
   the board XBee de-asserts CTS (the NUCLEO's USART2 with CR3.CTSE does the same in hardware),
   so the core's queue backs up and counts its own drops.

Everything is seeded, and nothing reads a clock, so a run is a pure function of its
configuration (lockstep determinism); real-time pacing is done by the caller (rfv.sil.runner).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from rfv.sil import plant as plant_mod
from rfv.sil.air import SERIAL_BUFFER, link_config
from rfv.sil.radio import RF_PACKET_MAX, LinkFaults, XbeePair
from rfv.sil.sensors.encoder import ENCODER_HYSTERESIS_DEG_E, EncoderPlan, QuadratureEncoder
from rfv.sil.sensors.frames import check_rotation
from rfv.sil.sensors.timing import BoardClock, BoardTiming
from rfv.sil.sensors.vn100 import Vn100Faults, Vn100Noise, Vn100Setup, Vn100Sim
from rfv.model.params import Params
from rfv.protocol.generated import BITS, LINK, FaultKind

PERIOD_S = LINK["sample_period"]  # the telemetry period [s] (messages.toml [link])
XBEE_MODES = {"transparent": 0, "api": 1, "api-escaped": 2}  # firmware rfv_config.xbee_mode
RESET_FLAGS = {name: 1 << bit for name, bit in BITS["ResetFlags"].items()}
#: periods planned at once in lockstep (0.5 s of board time): the physics, the encoder plans and
#: the VN-100's output are made a block at a time, and the block's periods run in few C calls;
#: the per-block cost of the Python and numpy work is spread over this many periods
LOCKSTEP_BLOCK = 250
#: periods of one VN-100 noise window (Vn100Sim.plan): its output a window at a time, each
#: window's noise drawn in one piece, so a block of any multiple of this gives the same bytes
VN_WINDOW = 25


def fault_record(kind: FaultKind, n: int) -> dict:
    """A plausible fault record (rfv_board_health fields) for an exception of ``kind`` in tick
    ``n``: the SCB fault status registers as the handler reads them (ARMv7-M ARM B3.2.15-B3.2.18)
    and a stacked PC/LR inside the firmware's flash."""
    pc, lr = 0x08001000 + 4 * (n % 1024), 0x08000F01
    if kind == FaultKind.BUS_FAULT:  # precise data bus error, BFAR valid
        return dict(fault_kind=kind, fault_cfsr=0x8200, fault_hfsr=0, fault_addr=0x60000000, fault_pc=pc, fault_lr=lr)
    if kind == FaultKind.MEM_MANAGE:  # data access violation, MMFAR valid
        return dict(fault_kind=kind, fault_cfsr=0x82, fault_hfsr=0, fault_addr=0x00000000, fault_pc=pc, fault_lr=lr)
    if kind == FaultKind.USAGE_FAULT:  # divide by zero
        return dict(fault_kind=kind, fault_cfsr=0x02000000, fault_hfsr=0, fault_pc=pc, fault_lr=lr)
    if kind == FaultKind.HARD_FAULT:  # escalated (FORCED)
        return dict(fault_kind=kind, fault_cfsr=0x0400, fault_hfsr=0x40000000, fault_pc=pc, fault_lr=lr)
    return dict(fault_kind=kind)


@dataclass
class BoardConfig:
    """Everything a run depends on (SI units)."""

    params: Params
    s0: list  # rolling initial state, rfv.model.dynamics.STATE_NAMES
    body_inputs: Callable | None = None  # t -> (FzB, MxB, MyB, MzB)
    seed: int = 0
    substeps: int = 1  # RK4 steps per period (see rfv.sil.plant: 1 = 2 ms is accurate; more is slower)
    xbee: str = "transparent"  # firmware xbee_mode: "transparent" | "api" | "api-escaped" (AP=2)
    # air model: "ideal" or a profile of rfv.sil.air (802.15.4, zigbee, ...). The default here is
    # the UART-only link with single Telemetry frames (what unit tests decode frame by frame);
    # `rfv sil`, the HIL tests and the benchmarks run on the profile the firmware's default
    # configuration targets (rfv.sil.air.DEFAULT_RADIO, with xbee="api").
    radio: str = "ideal"
    honour_cts: bool = True  # the board UART stops while the board XBee de-asserts CTS
    laptop_api: bool | None = None  # laptop XBee in API mode (default: same as xbee == "api")
    firmware: dict = field(default_factory=dict)  # rfv_config overrides (rfv.firmware.core.make_config)
    mounting: object = None  # physical VN-100 mounting M (default: the firmware's configured one)
    vn_noise: Vn100Noise = field(default_factory=Vn100Noise)
    vn_faults: Vn100Faults = field(default_factory=Vn100Faults)
    link_faults: LinkFaults = field(default_factory=LinkFaults)
    split_probability: float = 0.0  # transparent board XBee: random RF packet cuts
    rf_packet_max: int = RF_PACKET_MAX
    encoder_offsets: tuple[int, int] = (0, 0)
    # comparator hysteresis of the encoders [electrical degrees] (rfv.sil.sensors.encoder); 0: ideal
    encoder_hysteresis_deg_e: float = ENCODER_HYSTERESIS_DEG_E
    glitches: list = field(default_factory=list)  # (wheel 1|2, t [s], counts, spike)
    resets: list = field(default_factory=list)  # board (MCU) resets: t [s], or (t, FaultKind name)
    # VN-100 power-on state and wiring. The default is a sensor from the factory (115200 baud,
    # port 1, 8-bit checksums), which the firmware's boot has to find and switch; None opts out:
    # a sensor already set up (and saved) at the firmware's ins_baud, wired on port 1.
    vn_setup: Vn100Setup | None = field(default_factory=Vn100Setup)
    clock_source: int = 0  # ClockSource the board reports (1: HSE failed, running on the HSI)
    stuck_wheels: tuple = ()  # wheels (1, 2) whose encoder counter never moves (unplugged)
    use_edges: bool = True
    timing: BoardTiming = field(default_factory=BoardTiming)  # the board's time base (sensors/timing.py)
    block: int = LOCKSTEP_BLOCK  # periods planned at once (1 in real time for the lowest latency)
    parallel_physics: bool = False  # integrate the plant in a child process (rfv.sil.physics_worker)
    scenario: str | None = None  # name of the scenario this was made from (Scenario.board_config)
    tickfile: object = None  # path: record every core call (rfv.firmware.tickfile)
    rotors: object = None  # rfv.sil.esc.Rotors: closed loop, the firmware's ESC pulses drive the plant
    control_mode: int = 0  # firmware feedback law: 0 sliding mode, 1 PD baseline (rfv_core_set_control_mode)
    meta: dict = field(default_factory=dict)


class SimBoard:
    #: Reference path (tests): encoders sampled tick by tick (QuadratureEncoder.sample) and one
    #: ctypes call per core call, instead of the block's EncoderPlan and one rfv_board_period call.
    tick_by_tick = False

    def __init__(self, cfg: BoardConfig):
        from rfv.firmware.core import FirmwareCore, make_config

        self.cfg = cfg
        p = cfg.params
        if cfg.xbee not in XBEE_MODES:
            raise ValueError(f"xbee must be one of {', '.join(XBEE_MODES)}, got {cfg.xbee!r}")
        fw = {"wheel_radius": p.R, "half_track": p.L, "xbee_mode": XBEE_MODES[cfg.xbee]}
        # the firmware's link sized for the profile (rfv.sil.air.link_config); on ``ideal`` the
        # batch link is off (one Telemetry frame per period, the UART-only stream)
        fw.update(link_config(cfg.radio, cfg.xbee != "transparent"))
        fw.update(cfg.firmware)
        self.fw_config = make_config(**fw)
        self.period = self.fw_config.period_us * 1e-6
        self.firmware_mount = np.array(list(self.fw_config.mount), dtype=float).reshape(3, 3)
        mount = self.firmware_mount if cfg.mounting is None else check_rotation(cfg.mounting)
        writer = None
        if cfg.tickfile is not None:
            from rfv.firmware.tickfile import TickWriter
            meta = {"source": "rfv.sil.board", "seed": cfg.seed, **cfg.meta}
            writer = TickWriter(self.fw_config, meta=meta, path=cfg.tickfile)
        self.writer = writer
        self.core_obj = FirmwareCore(self.fw_config)
        if writer is None:  # the hot path of lockstep: FirmwareCore's calls go straight to C
            self.core = self.core_obj
        else:
            from rfv.firmware.tickfile import RecordingCore
            self.core = RecordingCore(self.core_obj, writer)
        body_inputs = cfg.body_inputs
        self.rotors = cfg.rotors
        if cfg.rotors is not None:
            # Closed loop: what the plant does in a period depends on the pulses of the tick
            # before, so the physics is integrated one period at a time (no integration ahead).
            if cfg.body_inputs is not None or cfg.parallel_physics:
                raise ValueError("rotors (closed loop) excludes body_inputs and parallel_physics")
            body_inputs = cfg.rotors.body_inputs
            self.AHEAD = 1
            if cfg.control_mode:
                self.core_obj.set_control_mode(cfg.control_mode)
        self.control_log: list = []  # closed loop: rfv_control_outputs of every tick (ControlOutputs.to_dict)
        self.plant = plant_mod.Plant(p, cfg.s0, body_inputs, period_s=self.period, substeps=cfg.substeps)
        vs = cfg.vn_setup if cfg.vn_setup is not None else Vn100Setup.configured(self.fw_config.ins_baud)
        self.vn = Vn100Sim(noise=cfg.vn_noise, mounting=mount, seed=cfg.seed, faults=cfg.vn_faults,
                           baud=vs.power_on_baud, port=vs.port, checksum=vs.checksum)
        self.vn.line_baud = self.core.ins_uart_baud()
        cpr = self.fw_config.enc_cpr
        hyst = cfg.encoder_hysteresis_deg_e
        self.enc = [QuadratureEncoder(cpr, self.fw_config.enc1_dir, cfg.encoder_offsets[0], hysteresis_deg_e=hyst),
                    QuadratureEncoder(cpr, self.fw_config.enc2_dir, cfg.encoder_offsets[1], hysteresis_deg_e=hyst)]
        for wheel, t, counts, spike in cfg.glitches:
            self.enc[wheel - 1].inject_glitch(t, counts, spike, self.period)
        api = cfg.xbee != "transparent"
        laptop_api = api if cfg.laptop_api is None else cfg.laptop_api
        self.radio_bytes_per_tick = self.fw_config.radio_baud / 10.0 * self.period
        self.radio = XbeePair(firmware_api=api, laptop_api=laptop_api, seed=cfg.seed,
                              rf_packet_max=cfg.rf_packet_max, split_probability=cfg.split_probability,
                              faults=cfg.link_faults, profile=cfg.radio, escaped=cfg.xbee == "api-escaped",
                              uart_bytes_per_period=self.radio_bytes_per_tick)
        self.cts_waits = 0  # periods in which CTS held the UART back
        self.chunked_periods = 0  # periods run by _chunk (rfv_board_periods), the rest by step()
        self.chunk_stops = [0] * 7  # many-period C calls by how they ended (RFV_RUN_STOP_*)
        self._air_run = None  # rfv_board_air_run of the many-period calls with the board XBee
        self._radio_credit = 0.0
        self._boot_t = 0.0  # board time [s] of the MCU's boot (the core's clock starts there)
        self.clock = BoardClock(cfg.timing, cfg.seed)
        self._host_in = bytearray()
        self.resets = sorted((r, None) if isinstance(r, (int, float)) else (float(r[0]), r[1])
                             for r in cfg.resets)
        self.fault_record: dict = {}  # the simulated no-init RAM: fault record kept across resets
        self._set_board_health(RESET_FLAGS["power_on"] | RESET_FLAGS["pin"])
        self.block = 1 if cfg.rotors is not None else max(1, int(cfg.block))
        # the VN-100's noise windows: VN_WINDOW periods where the block is a multiple of it (the
        # same output whatever the block), else the block
        self.vn_window = VN_WINDOW if self.block % VN_WINDOW == 0 else self.block
        self._rows: list = []
        self._ahead: list = []  # (t0, t1, blocks, nodes) integrated, not yet given to the VN-100
        self._enc_plans = None
        self._t_planned = 0.0
        self.worker = None
        if cfg.parallel_physics:
            from rfv.sil.physics_worker import PhysicsWorker
            self.worker = PhysicsWorker(p, cfg.s0, cfg.body_inputs, self.period, cfg.substeps, self.block)
        self.n = 0  # ticks done
        self.truth_rows: list[np.ndarray] = []  # truth at every tick (TRUTH_COLUMNS)
        self.keep_truth = True  # False: truth_rows stays empty (see stream_truth)
        self.truth_sink = None  # callable(row) taking every tick's truth row (stream_truth)
        self.last_row = None  # truth row of the last tick (TRUTH_COLUMNS)
        i = plant_mod.TRUTH_COLUMNS.index
        self._ith = (i("theta1"), i("theta2"))
        # step() reads these columns by position
        assert (i("t"), *self._ith, i("theta1_dot"), i("theta2_dot")) == (0, 5, 6, 13, 14)
        self._prime_encoders()

    def _prime_encoders(self) -> None:
        row = self.plant.row()
        for k in range(2):
            self.enc[k].sample([row[0]], [row[self._ith[k]]])
        self.last_row = row
        if self.keep_truth:
            self.truth_rows.append(row)

    @property
    def t(self) -> float:
        """Board time [s] of the last tick."""
        return self.n * self.period

    def host_write(self, data: bytes) -> None:
        """Bytes the host wrote to its serial port (delivered at the next period)."""
        self._host_in += data

    def _set_board_health(self, reset_flags: int) -> None:
        self.core.set_board_health(reset_flags=reset_flags, clock_source=self.cfg.clock_source,
                                   **self.fault_record)

    def _reset_board(self, now: float, fault: str | None = None) -> None:
        """MCU reset: the core reboots, its clock and the timers' counters restart at 0 (the radio
        UART's queue is lost); the VN-100 keeps power and its configuration. ``fault``: a
        FaultKind name: the run ended in that exception, whose handler kept a fault record in
        no-init RAM and reset the MCU (WATCHDOG: no handler ran, the watchdog reset it)."""
        self.core.reset()
        flags = RESET_FLAGS["pin"]
        if fault is not None:
            kind = FaultKind[fault]
            flags = RESET_FLAGS["iwdg"] if kind == FaultKind.WATCHDOG else RESET_FLAGS["software"]
            self.fault_record = fault_record(kind, self.n)
        self._set_board_health(flags)
        self._boot_t = now - self.period  # the MCU clock restarts; its first tick comes one period later
        self.clock = BoardClock(self.cfg.timing, self.cfg.seed + 1 + self.n)
        for k in range(2):
            e = self.enc[k]  # the counter restarts at 0 where the shaft is (at the last tick)
            e.offset = -(e.cell() + e._glitch_offset(now))
            e._edge = None
        self._radio_credit = 0.0

    #: VN-100 blocks integrated ahead at once (the physics and the encoder plans are computed for
    #: ``block * AHEAD`` periods; the VN-100 still generates ``block`` periods at a time, so its
    #: noise draws and reconfiguration windows are those of ``block``).
    AHEAD = 8

    def _plan_block(self) -> None:
        """The next ``block`` periods: truth rows and the VN-100's output for them (the physics is
        open loop: nothing the firmware does acts on it, so it is integrated ahead)."""
        if not self._ahead:
            self._integrate_ahead()
        t0, t1, blocks, nodes = self._ahead.pop(0)
        self._rows = blocks
        w = self.vn_window
        bounds = [t0] + [blocks[i][-1][0] for i in range(w - 1, len(blocks) - 1, w)] + [t1]
        self.vn.plan(bounds, plant_mod.interpolator(nodes))

    def _integrate_ahead(self) -> None:
        groups, arrays = [], []
        for _ in range(self.AHEAD):
            if self.worker is not None:
                t0 = self._t_planned
                blocks = self.worker.next_block()
                self._t_planned = blocks[-1][-1][0]
                self.plant.events = self.worker.events
                arrays.append(self.worker.nodes)
            else:
                t0 = self.plant.t
                blocks = self.plant.advance_many(self.block, groups[-1][2][-1][-1] if groups else None)
                self._t_planned = self.plant.t
                arrays.append(self.plant.nodes)
            groups.append((t0, self._t_planned, blocks))
        if all(a is not None for a in arrays):  # the compiled blocks' rows as they are (the same floats)
            nodes = np.concatenate([np.array([groups[0][2][0][0]])] + arrays)
        else:
            nodes = np.array([groups[0][2][0][0]] + [r for g in groups for b in g[2] for r in b[1:]])
        per_tick = len(groups[0][2][0]) - 1
        self._enc_plans = None  # EncoderPlan does the default capture (every count change) only
        # (closed loop: one period at a time, where sampling the encoders directly is cheaper)
        if self.rotors is None and all(getattr(e, "capture", "all") == "all" for e in self.enc):
            self._enc_plans = [EncoderPlan(self.enc[k], nodes[:, 0], nodes[:, 5 + k], nodes[:, 13 + k], per_tick)
                               for k in range(2)]
        start = 0
        for t0, t1, blocks in groups:
            end = start + len(blocks) * per_tick
            self._ahead.append((t0, t1, blocks, nodes[start:end + 1]))
            start = end

    def step(self) -> bytes:
        """Advance one period; return the bytes that appear on the laptop's port."""
        if not self._rows:
            self._plan_block()
        rows = self._rows.pop(0)
        t1 = rows[-1][0]
        if self.resets and self.resets[0][0] <= t1:
            _, fault = self.resets.pop(0)
            self._reset_board(t1, fault)
        core, vn = self.core, self.vn
        boot = self._boot_t
        vn.generate_to(t1)
        chunks = vn.deliver(t1)
        rx = b""
        if self._host_in or self.radio.has_status:
            rx = self.radio.laptop_to_board(bytes(self._host_in))
            self._host_in.clear()
        if self.tick_by_tick or self._enc_plans is None:
            t_nodes, th1, th2, th1d, th2d = zip(*[(r[0], r[5], r[6], r[13], r[14]) for r in rows])
            c1, e1 = self.enc[0].sample(t_nodes, th1, th1d)
            c2, e2 = self.enc[1].sample(t_nodes, th2, th2d)
        else:
            c1, e1 = self._enc_plans[0].sample()
            c2, e2 = self._enc_plans[1].sample()
        if self.cfg.stuck_wheels:
            if not hasattr(self, "_stuck"):
                self._stuck = {1: (c1, e1), 2: (c2, e2)}
            if 1 in self.cfg.stuck_wheels:
                c1, e1 = self._stuck[1]
            if 2 in self.cfg.stuck_wheels:
                c2, e2 = self._stuck[2]
        if boot:
            e1 = (e1[0], (e1[1] - int(round(boot * 1e9))) % (1 << 32))
            e2 = (e2[0], (e2[1] - int(round(boot * 1e9))) % (1 << 32))
        clock = self.clock
        now_us, edges = clock.tick(t1 - boot, (e1, e2))
        if not self.cfg.use_edges:
            edges = None
        self._radio_credit += self.radio_bytes_per_tick
        n_take = int(self._radio_credit)
        if self.cfg.honour_cts:
            room = self.radio.cts_room()
            if room is not None and room < n_take:
                n_take = room
                self.cts_waits += 1
        if self.writer is None and not self.tick_by_tick:
            # one C call for the period (rfv_board_period: the same core calls, in the order below)
            tx, out = core.period([(min(clock.now_us(tc - boot), now_us), data) for tc, data in chunks], rx,
                                  now_us, c1, c2, edges, n_take)
        else:
            if chunks:
                feed, poll = core.feed_ins, core.poll
                for tc, data in chunks:
                    feed(data)
                    poll(min(clock.now_us(tc - boot), now_us))  # polls precede the tick's read
            if rx:
                core.feed_radio(rx)
            core.tick(now_us, c1, c2, edges)
            tx = core.take_ins_tx()
            out = core.take_radio_tx(n_take) if n_take else b""
        vn.line_baud = core.ins_uart_baud()  # the baud the board's VN-100 UART runs at now
        if core.take_fault_clear():
            self.fault_record = {}
        if tx:
            vn.rewind(t1)  # windows after this period are made after the sensor has read tx
            vn.receive(tx, t1)
        if self.rotors is not None:
            ctl = self.core_obj.control()
            self.rotors.command(ctl.pwm_us, t1)
            if self.keep_truth:
                self.control_log.append(ctl.to_dict())
        self._radio_credit -= len(out)
        if len(out) < n_take:
            # The queue ran dry: the UART idled for the rest of the period and its unused
            # capacity is gone; only the fractional byte carries over, so a later burst is held
            # to radio_bytes_per_tick per period, as on the wire.
            self._radio_credit -= int(self._radio_credit)
        self.n += 1
        last = self.last_row = rows[-1]
        if self.keep_truth:
            self.truth_rows.append(last)
        elif self.truth_sink is not None:
            self.truth_sink(last)
        return self.radio.board_to_laptop(out, t1)

    def prepare(self) -> None:
        """Plan the first block now (its physics and encoder plans), as the first period would,
        and load the compiled code the block path calls (physics, encoder plans, tick records):
        a runner calls this before it starts its clock, so its factor is the run's, not the
        process's start. Nothing simulated changes."""
        if not self._rows:
            self._plan_block()
        if self._enc_plans is not None:  # the compiled tick records loaded (no tick: nothing changes)
            none = np.empty((0, 2), dtype=np.int64)
            self.clock.tick_many(np.empty(0), none, none)

    def run(self, duration: float) -> bytes:
        """Advance ``duration`` seconds; return all port bytes (for tests and files)."""
        n = int(round(duration / self.period))
        out = []
        while n > 0:
            k, data = self.advance(n)
            n -= k
            out.append(data)
        return b"".join(out)

    def advance(self, max_ticks: int) -> tuple[int, bytes]:
        """Advance at least one and at most ``max_ticks`` periods; returns (periods, port bytes).
        Where nothing the board does in them acts back before their end (see :meth:`_chunk`),
        the periods left of the planned block run in one C call; otherwise one :meth:`step`."""
        if max_ticks > 1 and self._chunk_ok():
            if not self._rows:
                self._plan_block()
            if self._enc_plans is not None:
                k, data = self._chunk(min(max_ticks, len(self._rows)))
                if k:
                    return k, data
        return 1, self.step()

    def _chunk_ok(self) -> bool:
        """Nothing outside the core acts on the coming periods but the planned sensor output:
        no tick-file recording or reference path, open loop, no host bytes or transmit status
        waiting, the VN-100's line good (a transmit status the radio has is given in the chunk)."""
        radio = self.radio
        return (self.writer is None and not self.tick_by_tick and self.rotors is None and not self.cfg.stuck_wheels
                and not self._host_in and self.vn.can_deliver_many()
                and (radio.module is not None or not radio.has_status
                     or (radio.firmware_api and bool(self.fw_config.xbee_tx_status))))

    def _encoder_state(self):
        return [(p.i, p.enc._edge, p.enc._last_c, p.enc._last_glitch, p.enc._last_out, p.enc._y) for p in self._enc_plans]

    def _restore_encoders(self, state) -> None:
        for p, (i, edge, last_c, last_glitch, last_out, y) in zip(self._enc_plans, state):
            p.i, p.enc._edge, p.enc._last_c, p.enc._last_glitch, p.enc._last_out = i, edge, last_c, last_glitch, last_out
            p.enc._y = y  # the hysteresis state (rfv.sil.sensors.encoder)

    def _chunk_io(self, rows, boot: float):
        """The inputs of the periods ``rows`` as step() makes them (VN-100 chunks and their poll
        times, encoder samples, the clock's tick records), as rfv_board_period_io records and
        the arrays they point into (kept alive in the returned dict)."""
        from rfv.firmware.core import PERIOD_IO_DTYPE

        m = len(rows)
        t1s = [r[-1][0] for r in rows]
        tick_of, tcs, datas = self.vn.deliver_many(t1s)
        enc = np.empty((m, 2), dtype=np.int64)
        edge_c = np.empty((m, 2), dtype=np.int64)
        edge_t = np.empty((m, 2), dtype=np.int64)
        for w, plan in enumerate(self._enc_plans):
            many = plan.sample_many(m)
            if many is not None:
                enc[:, w], edge_c[:, w], edge_t[:, w] = many
                continue
            sample = plan.sample
            for j in range(m):
                c, (ec, et) = sample()
                enc[j, w], edge_c[j, w], edge_t[j, w] = c, ec, et
        t_b = np.array(t1s) - boot
        if boot:
            edge_t = (edge_t - int(round(boot * 1e9))) % (1 << 32)
        now_us, recs = self.clock.tick_many(t_b, edge_c, edge_t)
        io = np.zeros(m, dtype=PERIOD_IO_DTYPE)
        keep = {}
        if datas:
            n_chunks = np.bincount(tick_of, minlength=m)
            polls = np.minimum(self.clock.now_us_many(np.array(tcs) - boot), now_us[tick_of])
            polls = np.ascontiguousarray(polls, dtype=np.uint64)
            lens = np.fromiter(map(len, datas), dtype=np.int64, count=len(datas))
            ends_abs = np.cumsum(lens)
            first = np.concatenate([[0], np.cumsum(n_chunks)[:-1]]).astype(np.int64)
            start_byte = np.concatenate([[0], ends_abs])[first]  # byte offset of each period's first chunk
            ends = np.ascontiguousarray(ends_abs - start_byte[tick_of], dtype=np.uint64)
            ins = np.frombuffer(b"".join(datas), dtype=np.uint8)
            keep.update(ins=ins, ends=ends, polls=polls)
            io["ins"] = ins.ctypes.data + start_byte
            io["ends"] = ends.ctypes.data + 8 * first
            io["poll_us"] = polls.ctypes.data + 8 * first
            io["n_chunks"] = n_chunks
        io["now_us"] = now_us
        io["enc1_count"] = enc[:, 0]
        io["enc2_count"] = enc[:, 1]
        if self.cfg.use_edges:
            edges = np.ascontiguousarray(recs, dtype=np.uint32)
            keep["edges"] = edges
            io["edges"] = edges.ctypes.data + 16 * np.arange(m)
        ins_out = np.empty(self.core_obj.TAKE_CHUNK, dtype=np.uint8)
        stride = int(self.radio_bytes_per_tick) + 2  # a period's take: the credit's whole part
        if self.radio.module is not None:  # CTS: the credit grows while held; a take is at most the room
            stride += SERIAL_BUFFER
        radio_out = np.empty(m * stride, dtype=np.uint8)
        keep.update(ins_out=ins_out, radio_out=radio_out, stride=stride)
        io["ins_out"] = ins_out.ctypes.data
        io["ins_max"] = ins_out.size
        io["radio_out"] = radio_out.ctypes.data + stride * np.arange(m)
        return io, keep

    def _chunk(self, m: int) -> tuple[int, bytes]:
        """Up to ``m`` periods of the planned block in C calls of many periods, the same bytes
        and state as ``m`` calls of :meth:`step`. The inputs of the periods (VN-100 chunks,
        encoder samples, tick records) are made for all ``m`` first. With a radio profile the
        board XBee runs inside the call (rfv_board_periods_air: its CTS, packets, air time and
        transmit statuses period by period, as step() runs it); on the ideal radio the call is
        rfv_board_periods, which stops after a period that sent radio bytes where the radio
        answers them with transmit statuses (they go to the core in the next period, as in
        step()). A call stops early after a period that acts back on the sensors (bytes for the
        VN-100, its UART's baud, the fault record); then the sensors are put back and their
        inputs made again for the periods run. Returns (periods run, port bytes)."""
        rows = self._rows[:m]
        if self.resets:  # a board reset is step()'s
            t_reset = self.resets[0][0]
            m = next((j for j, r in enumerate(rows) if t_reset <= r[-1][0]), m)
            rows = rows[:m]
        if m == 0:
            return 0, b""
        boot = self._boot_t
        vn, radio, core = self.vn, self.radio, self.core_obj
        vn.generate_to(rows[-1][-1][0])
        saved = vn.delivery_state(), self._encoder_state(), self.clock.state()
        io, keep = self._chunk_io(rows, boot)
        t1s = [r[-1][0] for r in rows]
        if radio.module is not None:
            j, run, port = self._run_air(io, keep, t1s, m)
        else:
            j, run, port = self._run_ideal(io, keep, t1s, m)
        if j == 0:
            vn.restore_delivery(saved[0])
            self._restore_encoders(saved[1])
            self.clock.restore(saved[2])
            return 0, b""
        k = j
        self.chunked_periods += k
        if k < m:
            vn.restore_delivery(saved[0])
            self._restore_encoders(saved[1])
            self.clock.restore(saved[2])
            self._chunk_io(rows[:k], boot)  # the sensors as after the k periods run
        vn.line_baud = run.ins_baud
        if run.fault_clear:
            self.fault_record = {}
        n_ins = int(io["ins_n"][k - 1])
        if n_ins:
            tx = keep["ins_out"][:n_ins].tobytes()
            if n_ins == core.TAKE_CHUNK:
                tx += core.take_ins_tx()
            vn.rewind(t1s[k - 1])  # windows after this period are made after the sensor has read tx
            vn.receive(tx, t1s[k - 1])
        self.n += k
        lasts = [r[-1] for r in rows[:k]]
        self.last_row = lasts[-1]
        if self.keep_truth:
            self.truth_rows.extend(lasts)
        elif self.truth_sink is not None:
            for row in lasts:
                self.truth_sink(row)
        del self._rows[:k]
        return k, b"".join(port)

    #: rfv_air_packet records a many-period call may return (the C call stops before a period
    #: that could need more, and is called again)
    AIR_PACKETS = 2048
    AIR_DRAWS = 1024  # backoff draws fed to the module before each call (the same rule)

    def _run_air(self, io, keep, t1s, m: int):
        """The periods io[0:m] with the board XBee in the C call (rfv_board_periods_air);
        returns (periods run, the run record, port bytes)."""
        from rfv.firmware import air_module as am

        radio, module = self.radio, self.radio.module
        if self._air_run is None:
            self._air_lib = am.library()
            self._air_run = am.BoardAirRun()
            self._air_run_ptr = ctypes.byref(self._air_run)
            self._air_packets = np.empty(self.AIR_PACKETS, dtype=am.PACKET_DTYPE)
        run, pk, fn = self._air_run, self._air_packets, self._air_lib.rfv_board_periods_air
        t_end = np.array(t1s, dtype=np.float64)
        run.radio_bytes_per_period = self.radio_bytes_per_tick
        run.packets, run.packets_max = pk.ctypes.data, len(pk)
        run.honour_cts = 1 if self.cfg.honour_cts else 0
        port: list = []
        j = 0
        core_h, mod_h = self.core_obj._h, module._h
        while j < m:
            module.ensure_draws(self.AIR_DRAWS)
            run.radio_credit, run.ins_baud = self._radio_credit, self.vn.line_baud
            run.t_end = t_end.ctypes.data + 8 * j
            run.n_packets, run.cts_waits = 0, 0
            k = fn(core_h, mod_h, io[j:].ctypes.data, m - j, self._air_run_ptr)
            self._radio_credit = run.radio_credit
            self.cts_waits += run.cts_waits
            self.chunk_stops[min(run.stop, len(self.chunk_stops) - 1)] += 1
            if run.n_packets:
                n = run.n_packets
                lens = pk["len"][:n].tolist()
                raw = pk["rf"][:n].tobytes()
                w = am.MAX_RF
                port.append(radio.deliver_rf([raw[i * w:i * w + c] for i, c in enumerate(lens)],
                                             pk["start"][:n].tolist()))
            j += k
            if run.stop != am.STOP_DRAWS:
                break
            if k == 0 and run.n_packets == 0 and module.state().draws >= self.AIR_DRAWS:
                raise AssertionError("rfv_board_periods_air made no progress")
        return j, run, port

    def _run_ideal(self, io, keep, t1s, m: int):
        """The periods io[0:m] on the ideal radio (rfv_board_periods); where the radio answers
        transmit requests with statuses, a call ends after each period that sent radio bytes and
        the statuses go to the core in the next period. Returns (periods run, run record, port
        bytes)."""
        radio, core = self.radio, self.core_obj
        statuses = radio.firmware_api and bool(self.fw_config.xbee_tx_status)
        buf, stride = keep["radio_out"], keep["stride"]
        plain = radio._plain
        port: list = []
        j, run, rx_keep = 0, None, []
        while j < m:
            if statuses and radio.has_status:  # step(): laptop_to_board at the start of the period
                rx = radio.laptop_to_board(b"")
                arr = np.frombuffer(rx, dtype=np.uint8)
                rx_keep.append(arr)
                io["radio_in"][j], io["radio_len"][j] = arr.ctypes.data, len(rx)
            k, run = core.periods(io[j:m], self._radio_credit, self.radio_bytes_per_tick, self.vn.line_baud,
                                  stop_after_radio=statuses)
            self.chunk_stops[run.stop] += 1
            self._radio_credit = run.radio_credit
            radio_n = io["radio_n"][j:j + k].tolist()
            if plain and max(radio_n) <= radio.rf_packet_max:  # board_to_laptop: the bytes as they are
                parts = [buf[(j + i) * stride: (j + i) * stride + c].tobytes() for i, c in enumerate(radio_n) if c]
                radio.rf_packets += len(parts)
                port += parts
            else:
                b2l = radio.board_to_laptop
                for i, c in enumerate(radio_n):
                    if c:
                        p = j + i
                        port.append(b2l(buf[p * stride: p * stride + c].tobytes(), t1s[p]))
            j += k
            if run.stop in (1, 2, 3):  # bytes for the VN-100, its baud, the fault record
                break
        return j, run, port

    def flush_radio(self) -> bytes:
        """Port bytes of what the core had queued for its radio UART after the last tick: the
        UART goes on sending it after the run ends (call once, at the end of a run)."""
        if self.radio.module is None:
            return self.radio.board_to_laptop(self.core.take_radio_tx(), self.t)
        out, t = bytearray(), self.t
        for _ in range(100000):  # the UART and the module, period by period, until both are empty
            t += self.period
            room = self.radio.cts_room() if self.cfg.honour_cts else None
            n = int(self.radio_bytes_per_tick) if room is None else min(room, int(self.radio_bytes_per_tick))
            data = self.core.take_radio_tx(n) if n else b""
            out += self.radio.board_to_laptop(data, t)
            if n and len(data) < n and self.radio.module.fill == 0:  # the core's queue is empty
                break
        return bytes(out + self.radio.flush_module(t))

    def truth(self) -> np.ndarray:
        """Truth rows at t = 0 and at every tick (TRUTH_COLUMNS), when kept (keep_truth)."""
        return np.array(self.truth_rows)

    def stream_truth(self, sink) -> None:
        """Give every truth row to ``sink(row)`` instead of keeping it (memory stays flat over
        a long run): the rows so far now, every later tick's row as it is made. ``sink=None``
        keeps nothing."""
        if sink is not None:
            for row in self.truth_rows:
                sink(row)
        self.truth_rows = []
        self.keep_truth = False
        self.truth_sink = sink

    def state(self) -> dict:
        return self.core_obj.state()

    def close(self) -> None:
        if self.worker is not None:
            self.worker.close()
            self.worker = None
        if self.writer is not None:
            self.writer.save()
            self.writer = None
        self.core_obj.close()
