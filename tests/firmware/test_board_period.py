"""rfv_board_period (firmware/boards/hosted/board_period.h) through FirmwareCore.period is the
same as the separate core calls it stands for: two cores driven by the same VN-100 stream,
encoder counts, edges and host bytes, one with period() and one call by call, produce the same
bytes for the VN-100 and the radio every period and end in the same state."""

import numpy as np

from rfv.sil.sensors.vn100 import Vn100Sim
import ctypes

from rfv.firmware.core import BoardPeriodIO, FirmwareCore


def test_period_equals_the_separate_calls(host_library):
    assert ctypes.sizeof(BoardPeriodIO) == 120  # static_assert of core_c_api.cpp (64-bit host)
    a, b = FirmwareCore(), FirmwareCore()
    vn_a, vn_b = Vn100Sim(seed=3), Vn100Sim(seed=3)
    C = np.eye(3)

    def truth(times):
        n = len(times)
        return np.repeat(C[None], n, 0), np.tile([0.1, 0.2, 0.3], (n, 1))

    period = 0.002
    n_chunks = n_big = n_radio_full = 0
    for i in range(1, 1501):
        t0, t1 = (i - 1) * period, i * period
        if (i - 1) % 25 == 0:
            vn_a.generate(t0, t0 + 25 * period, truth)
            vn_b.generate(t0, t0 + 25 * period, truth)
        ca, cb = vn_a.deliver(t1), vn_b.deliver(t1)
        assert ca == cb
        chunks = [(int(tc * 1e6 + 0.5), d) for tc, d in ca]
        if i == 700:  # more chunks than one call takes: split across separate calls
            chunks = [(chunks[0][0] if chunks else 1399000, bytes([x])) for x in b"$VNRRG,05*XX\r\n" * 2]
        n_chunks += len(chunks)
        n_big += len(chunks) > FirmwareCore.PERIOD_CHUNKS
        host = b"\xa5\x5a" if i % 100 == 0 else b""  # radio bytes (not a valid frame: counted, not acted on)
        edges = ((3 * i, 1000 * i), (5 * i, 1000 * i + 7)) if i % 3 else None
        now = int(t1 * 1e6 + 0.5)
        radio_max = 20 if i % 200 else 5000  # bounded (the rest stays queued), and beyond one C take
        ins_a, radio_a = a.period(chunks, host, now, 3 * i, (1 << 32) - i, edges, radio_max)
        for poll_us, data in chunks:
            b.feed_ins(data)
            b.poll(poll_us)
        if host:
            b.feed_radio(host)
        b.tick(now, 3 * i, (1 << 32) - i, edges)
        ins_b, radio_b = b.take_ins_tx(), b.take_radio_tx(radio_max)
        assert (ins_a, radio_a) == (ins_b, radio_b), i
        n_radio_full += len(radio_a) == 20
        if ins_a:
            vn_a.receive(ins_a, t1)
            vn_b.receive(ins_b, t1)
    sa, sb = a.state(), b.state()
    assert sa == sb
    assert n_chunks > 1000 and n_big == 1 and n_radio_full > 10  # the paths were exercised
    assert sa["ins_state"] == 1  # the core configured the simulated VN-100 through period()
    a.close()
    b.close()
