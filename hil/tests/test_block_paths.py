"""The block (vectorised) paths of the simulated board give the same results as the
tick-by-tick reference code: rfv.sil.sensors.encoder.EncoderPlan against QuadratureEncoder.sample,
and a whole lockstep run of SimBoard against its tick-by-tick reference path."""

import math

import numpy as np
import pytest

from rfv.sil.sensors.encoder import EncoderPlan, QuadratureEncoder


def _truth(n_nodes, dt, rng):
    """A wheel angle with rates that reverse, stall and spin fast (rad, rad/s at the nodes)."""
    t = np.arange(n_nodes) * dt
    w = 30.0 * np.sin(2 * math.pi * 0.7 * t) + rng.normal(0, 0.5, n_nodes)
    w[n_nodes // 3: n_nodes // 3 + 40] = 0.0  # standing still: no edges for a while
    th = np.concatenate([[0.3], 0.3 + np.cumsum(0.5 * (w[1:] + w[:-1]) * dt)])
    return t.tolist(), th.tolist(), w.tolist()


@pytest.mark.parametrize("hysteresis", [0.0, 12.0, 60.0])
@pytest.mark.parametrize("substeps", [1, 3])
@pytest.mark.parametrize("with_rates", [True, False])
def test_encoder_plan_equals_tick_by_tick_sample(substeps, with_rates, hysteresis):
    rng = np.random.default_rng(substeps)
    dt = 0.002 / substeps
    n_ticks = 600
    t, th, w = _truth(n_ticks * substeps + 1, dt, rng)
    ref = QuadratureEncoder(1024, -1, offset=(1 << 32) - 50, hysteresis_deg_e=hysteresis)
    blk = QuadratureEncoder(1024, -1, offset=(1 << 32) - 50, hysteresis_deg_e=hysteresis)
    for e in (ref, blk):
        e.inject_glitch(0.301, 40, spike=True)
        e.inject_glitch(0.7, -3)
        e.sample([t[0]], [th[0]])  # primed at t = 0 as the board does
    out_ref, out_blk = [], []
    for i in range(n_ticks):
        a, b = i * substeps, (i + 1) * substeps + 1
        out_ref.append(ref.sample(t[a:b], th[a:b], w[a:b] if with_rates else None))
    block = 25
    for b0 in range(0, n_ticks, block):
        a, b = b0 * substeps, (b0 + block) * substeps + 1
        plan = EncoderPlan(blk, t[a:b], th[a:b], w[a:b] if with_rates else None, substeps)
        assert len(plan) == block
        out_blk += [plan.sample() for _ in range(block)]
    assert out_blk == out_ref  # same counters and the same capture (count, time_ns), every tick
    edges = {o[1] for o in out_ref}
    assert len(edges) > 300  # the capture really moved


def _fault_cfg(**kw):
    from rfv.sil import scenarios
    from rfv.sil.radio import LinkFaults
    from rfv.sil.sensors.vn100 import Vn100Faults
    return scenarios.get("lift-off").board_config(
                       seed=8,
                       vn_faults=Vn100Faults(crc_error_windows=[(0.5, 0.55)], crc_error_probability=0.01,
                                             silent_windows=[(0.8, 0.9)]),
                       link_faults=LinkFaults(loss_windows=[(0.3, 0.32)], byte_loss_probability=0.002,
                                              corrupt_probability=0.002),
                       glitches=[(1, 0.501, 5000, True), (2, 0.9, 7, False)], resets=[1.2], **kw)


@pytest.mark.parametrize("kw", [dict(), dict(xbee="api", laptop_api=True, split_probability=0.05, substeps=2, block=7)])
def test_board_block_path_equals_tick_by_tick_reference(kw):
    from rfv.sil.board import SimBoard
    out = []
    for reference in (False, True):
        b = SimBoard(_fault_cfg(**kw))
        b.tick_by_tick = reference
        b.host_write(b"\xa5\x5a\x00")  # host bytes reach the core too
        data = b.run(1.3)
        out.append((data, b.truth().tobytes(), b.state(), b.vn.packets_corrupted, b.radio.bytes_lost,
                    [e.kind for e in b.plant.events]))
        b.close()
    assert out[0] == out[1]
    data, _, state, corrupted, lost, events = out[0]
    assert len(data) > 20000 and corrupted > 0 and lost > 0 and events == ["lift-off", "touch-down"]


@pytest.mark.parametrize("substeps", [1, 2])
def test_plant_advance_many_equals_advance(substeps):
    """Plant.advance_many (zero-input rolling: one compiled rfv.model.fast.rk4_nodes block, or
    simulate.rk4_steps for a short one, wheel rates from its rates) gives the rows of
    period-by-period Plant.advance (rk4_step one sub-step at a time, dynamics.wheel_rates), float
    for float."""
    from rfv.sil import scenarios
    from rfv.sil.plant import Plant
    sc = scenarios.get("yaw-kick")
    p = scenarios.params_for(sc, None)
    a = Plant(p, sc.s0(), None, substeps=substeps)
    b = Plant(p, sc.s0(), None, substeps=substeps)
    many = a.advance_many(57) + a.advance_many(3) + a.advance_many(40, None)  # compiled, Python, compiled
    one, last = [], None
    for _ in range(100):
        one.append(b.advance(last))
        last = one[-1][-1]
    assert many == one and a.s == b.s and a.t == b.t and a.n == b.n == 100 * substeps


def _chunk_case(name):
    from rfv.sil import scenarios
    from rfv.sil.air import DEFAULT_RADIO
    from rfv.sil.radio import LinkFaults
    from rfv.sil.sensors.vn100 import Vn100Faults, Vn100Setup
    faults = dict(vn_faults=Vn100Faults(crc_error_windows=[(0.5, 0.55)], crc_error_probability=0.01,
                                        silent_windows=[(0.8, 0.9)]),
                  link_faults=LinkFaults(loss_windows=[(0.3, 0.36), (1.25, 1.3)], byte_loss_probability=0.002,
                                         corrupt_probability=0.002),
                  glitches=[(1, 0.501, 5000, True), (2, 0.9, 7, False), (1, 1.201, 4000, True)],
                  resets=[0.7, (1.1, "BUS_FAULT")])
    kw = {"default": {}, "factory-vn100": {"vn_setup": Vn100Setup()},
          "802.15.4": {"radio": "802.15.4"},
          "802.15.4-cts": {"radio": "802.15.4", "firmware": {"link_rf_payload": 0}},  # too much for the air
          "802.15.4-api": {"radio": DEFAULT_RADIO, "xbee": "api"},
          "802.15.4-api-faults": {"radio": DEFAULT_RADIO, "xbee": "api", "vn_setup": Vn100Setup(), **faults},
          "ideal-faults": faults,
          "zigbee-escaped": {"radio": "zigbee", "xbee": "api-escaped"},
          "escaped-no-cts": {"radio": DEFAULT_RADIO, "xbee": "api-escaped", "honour_cts": False,
                             "firmware": {"link_rf_payload": 0}},
          "api-status": {"xbee": "api", "firmware": {"xbee_tx_status": 1}},
          "resets": {"resets": [0.7, (1.1, "BUS_FAULT")], "encoder_offsets": (5, (1 << 32) - 9)}}[name]
    return scenarios.get("yaw-kick").board_config(seed=4, **kw)


CHUNK_CASES = ["default", "factory-vn100", "802.15.4", "802.15.4-cts", "802.15.4-api", "802.15.4-api-faults", "ideal-faults",
               "zigbee-escaped", "escaped-no-cts", "api-status", "resets"]


@pytest.mark.parametrize("case", CHUNK_CASES)
def test_chunked_run_equals_tick_by_tick(case):
    """SimBoard.run goes through the many-period C calls (rfv_board_periods, or
    rfv_board_periods_air with the board XBee in the loop; the sensors' inputs a block at a
    time); the port bytes, truth, core state, the VN-100's commands and the radio module's
    counters equal the tick-by-tick reference path's, byte for byte, on the default link
    (802.15.4 API with transmit statuses), transparent, the ideal radio, and with faults."""
    from rfv.sil.board import SimBoard
    out, boards = [], []
    for reference in (False, True):
        b = SimBoard(_chunk_case(case))
        b.tick_by_tick = reference
        data = b.run(0.9) + b.run(0.6)
        mod = b.radio.module
        out.append((data, b.flush_radio(), b.truth().tobytes(), b.state(), b.core_obj.link_state(), b.vn.commands,
                    b.cts_waits, b.radio.rf_packets, b.radio.bytes_lost, b.radio.bytes_corrupted, b.clock.state()[:2],
                    b.vn.packets_corrupted,
                    None if mod is None else (mod.bytes_in, mod.packets, mod.air_bytes, mod.bytes_dropped,
                                              mod.frames_broken, mod.status_failed, mod.too_large, mod.busy_s)))
        boards.append((b.chunked_periods, list(b.chunk_stops)))
        b.close()
    assert out[0] == out[1]
    (chunked, stops), (ref_chunked, _) = boards
    data, st, mod = out[0][0], out[0][3], out[0][-1]
    assert ref_chunked == 0 and len(data) > 7000
    assert chunked > 0.8 * 750  # most of the 1.5 s in many-period calls
    assert stops[1] >= 2  # calls ended at the core's commands to the VN-100 (it answers them)
    if mod is not None:  # the XBee in the C call: a call ends only where the sensors or a reset need it
        assert sum(stops) <= 30 and stops[5] == 0
    if case == "802.15.4-cts":
        assert out[0][6] > 300 and st["tx_drops"] > 10  # CTS held the UART back inside the calls, the queue overflowed
    if case in ("802.15.4-api", "zigbee-escaped", "api-status"):  # 0x8B statuses (ZigBee: 35 kb/s, fewer)
        assert out[0][4]["tx_status_ok"] > (50 if case == "zigbee-escaped" else 100)
    if case == "api-status":  # the ideal radio: a call ends after each period that sent radio bytes
        assert stops[5] > 100
    if case == "802.15.4-api-faults":  # acknowledged packets in the loss windows failed, after retries
        # (the core's counters restart at its resets: it has seen the failures since its last boot)
        assert mod[5] >= out[0][4]["tx_status_failed"] > 0 and out[0][4]["tx_status_ok"] > 15
    if case.endswith("faults"):  # bytes lost and corrupted on the link, VN-100 packets corrupted, glitches seen
        assert out[0][8] > 0 and out[0][9] > 0 and out[0][11] > 0 and st["ins_crc_errors"] > 0
        assert st["encoder_glitches"] > 0
    if case == "escaped-no-cts":  # the module drops what overflows its buffer and skips the broken frames
        assert mod[3] > 1000 and mod[4] > 20


def _packetise_reference(stream: bytes, escaped: bool, np_max: int):
    """Transmit requests found in a byte stream by the module's rules, written over
    rfv.sil.air.split_api_frame: (frame id, RF data) of each good 0x10 request within NP, the
    number of broken frames and of requests refused for size."""
    from rfv.protocol import xbee
    from rfv.sil import air
    buf, found, broken, large = bytearray(stream), [], 0, 0
    while buf:
        i = buf.find(b"\x7e")
        if i < 0:
            break
        del buf[:i]
        r = air.split_api_frame(buf, escaped)
        if r is None:
            break
        used, data = r
        del buf[:used]
        if data is None:
            broken += 1
        elif data[0] == xbee.TRANSMIT_REQUEST and len(data) >= air.TX_RF_OFFSET:
            if len(data) - air.TX_RF_OFFSET > np_max:
                large += 1
            else:
                found.append((data[1], bytes(data[air.TX_RF_OFFSET:])))
    return found, broken, large


@pytest.mark.parametrize("escaped", [False, True])
def test_module_parser_equals_split_api_frame(escaped):
    """The board XBee model (C, rfv_air_accept) finds the same transmit requests, broken frames
    and oversized requests in a damaged stream as rfv.sil.air.split_api_frame: requests with
    bytes that need escaping, bad checksums, cut frames, garbage between frames, other frame
    types."""
    from rfv.protocol import xbee
    from rfv.sil import air
    rng = np.random.default_rng(7 + escaped)
    parts = []
    for i in range(300):
        rf = rng.integers(0, 256, int(rng.integers(0, 110))).astype(np.uint8).tobytes()
        if i % 7 == 0:
            rf = b"\x7e\x7d\x11\x13" + rf  # bytes API mode 2 escapes
        f = bytearray(xbee.transmit_request(rf, frame_id=int(rng.integers(0, 256)), escaped=escaped))
        kind = rng.integers(0, 8)
        if kind == 0:
            f[-1] ^= 0x55  # bad checksum
        elif kind == 1:
            f = f[:int(rng.integers(1, len(f)))]  # cut short, the next frame starts
        elif kind == 2:
            f = bytearray(rng.integers(0, 256, 5).astype(np.uint8).tobytes()) + f  # garbage before
        elif kind == 3:
            f = bytearray(xbee.api_frame(b"\x08\x01NI", escaped))  # an AT command: not a packet
        parts.append(bytes(f))
    stream = b"".join(parts)
    prof = air.profile("802.15.4")
    m = air.BoardModule(prof, api=True, escaped=escaped, seed=3)
    got, t = [], 0.0
    for a in range(0, len(stream), 40):  # 40 bytes a period; the channel is drained each period
        m.accept(stream[a:a + 40], t)
        t += 1.0
        got += [(p.frame_id, p.rf) for p in m.advance(t)]
    got += [(p.frame_id, p.rf) for p in m.flush(t)]
    found, broken, large = _packetise_reference(stream, escaped, prof.max_rf_payload)
    assert m.bytes_dropped == 0
    assert got == found and m.frames_broken == broken and m.too_large == large
    assert len(found) > 150 and broken > 20 and large > 5


def test_clock_tick_many_equals_tick():
    from rfv.sil.sensors.timing import BoardClock, BoardTiming
    rng = np.random.default_rng(5)
    n = 3000
    t = 0.002 * np.arange(1, n + 1)
    counts = np.cumsum(rng.integers(-3, 4, (n, 2)), axis=0) % (1 << 32)
    times = (np.round(t * 1e9)[:, None] - rng.integers(0, 3000, (n, 2))) % (1 << 32)
    counts[500:600] = counts[499]  # standing still: the same edge again
    times[500:600] = times[499]
    tm = BoardTiming(read_late_probability=0.3, edge_late_probability=0.3, edge_late_s=4e-6)
    a, b = BoardClock(tm, 2), BoardClock(tm, 2)
    ref = [a.tick(float(t[i]), ((int(counts[i, 0]), int(times[i, 0])), (int(counts[i, 1]), int(times[i, 1]))))
           for i in range(n)]
    got = []
    for lo in range(0, n, 37):
        now, rec = b.tick_many(t[lo:lo + 37], counts[lo:lo + 37], times[lo:lo + 37])
        got += [(int(now[j]), tuple((int(rec[j, w, 0]), int(rec[j, w, 1])) for w in range(2))) for j in range(len(now))]
    assert got == ref and a.state()[:2] == b.state()[:2]
    assert sum(r[1][0] != (int(counts[i, 0]), None) and r[1][0][0] != counts[i, 0] for i, r in enumerate(ref)) > 50


@pytest.mark.parametrize("case", ["802.15.4-api-faults", "default", "factory-vn100"])
def test_block_size_does_not_change_the_stream(case):
    """The VN-100's noise is drawn per 25-period window (Vn100Sim.plan), and a command rewinds
    the windows not begun, so a board planning 250 periods at once gives the bytes, truth,
    state and VN-100 counters of one planning 25 at a time (and of the tick-by-tick path)."""
    import dataclasses

    from rfv.sil.board import SimBoard
    outs = []
    for block, reference in ((25, False), (250, False), (250, True)):
        b = SimBoard(dataclasses.replace(_chunk_case(case), block=block))
        b.tick_by_tick = reference
        data = b.run(0.7) + b.run(0.8) + b.flush_radio()
        outs.append((data, b.truth().tobytes(), b.state(), b.vn.commands, b.vn.packets_sent, b.vn.packets_corrupted))
        b.close()
    assert outs[0] == outs[1] == outs[2]
    assert len(outs[0][3]) >= 2 and outs[0][4] > 900  # commands to the sensor, its output streamed


def test_prepare_changes_nothing_simulated():
    """SimBoard.prepare (what rfv.sil.runner calls before its clock starts: the first block
    planned, the compiled code loaded) leaves the run's bytes, truth and state as they are."""
    from rfv.sil.board import SimBoard
    outs = []
    for prepared in (False, True):
        b = SimBoard(_chunk_case("802.15.4-api"))
        if prepared:
            b.prepare()
            b.prepare()
        data = b.run(0.8) + b.flush_radio()
        outs.append((data, b.truth().tobytes(), b.state(), b.clock.state()[:2], b.vn.packets_sent))
        b.close()
    assert outs[0] == outs[1] and len(outs[0][0]) > 3000
