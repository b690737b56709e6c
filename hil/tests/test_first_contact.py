"""The simulated board as unforgiving as the real parts: the board's time base (edge stamps with
interrupt latency, the cycle counter's quantisation), and what the firmware must survive."""

import numpy as np

from rfv.sil import scenarios
from rfv.sil.board import BoardConfig, SimBoard
from rfv.sil.sensors.timing import BoardClock, BoardTiming


def _roll(v0=1.2, **kw):
    sc = scenarios.get("straight-roll")
    p = scenarios.params_for(sc, None)
    return SimBoard(BoardConfig(params=p, s0=sc.s0(v0=v0, alpha0=0.02), body_inputs=sc.inputs_for(p), **kw))


def test_board_clock_gives_negative_edge_ages():
    """The harder time base does produce edges stamped after now_us x 1000 (the case of the
    time-base defect): with the newest edge's age uniform over one edge spacing (333 us at
    3000 edges/s) about 0.2 % of the ticks, i.e. 0.9 per second and wheel at 0.6 m/s."""
    clk = BoardClock(BoardTiming(), seed=1)
    neg = 0
    for n in range(1, 20001):
        t = n * 0.002
        t_edge = t - float(clk.rng.uniform(0.0, 3.3e-4))
        now_us, ((_, stamp), _) = clk.tick(t, ((n, int(round(t_edge * 1e9)) % 2**32), (0, 0)))
        neg += ((now_us * 1000 - stamp) % 2**32) > 2**31
    assert 20 < neg < 80, neg  # 0.1 .. 0.4 % of 20000 ticks


def test_rolling_at_0_6_m_s_the_wheel_rate_never_drops_to_zero_and_contact_holds():
    """Time-base defect: edges stamped in exact ns after the tick's whole microsecond had a
    negative age, read as ~4.29 s: the wheel rate read 0 for two ticks and the contact flag
    (debounce 2) dropped, about 0.9 times/s per wheel at 0.6 m/s. On the simulated board with the
    real time base, 3 s of rolling from 1.2 m/s (it slows down to 0.45 m/s): no tick with a
    wheel rate 10 % below the truth, contact held throughout."""
    b = _roll(seed=2)
    rates, flags = [], []
    for _ in range(1500):
        b.step()
        st = b.state()
        rates.append((st["theta1_dot"], st["theta2_dot"]))
        flags.append(st["flags"])
    truth = b.truth()[1:]
    from rfv.sil.plant import TRUTH_COLUMNS
    i1, i2 = TRUTH_COLUMNS.index("theta1_dot"), TRUTH_COLUMNS.index("theta2_dot")
    rates = np.array(rates)[100:]
    t1, t2 = truth[100:, i1], truth[100:, i2]
    assert np.abs(t1).min() > 3.0  # rolling all along (0.6 m/s on R = 0.127 m: 4.7 rad/s)
    assert np.abs(t1).max() > 8.0
    ratio = np.minimum(rates[:, 0] / t1, rates[:, 1] / t2)
    assert ratio.min() > 0.9, ratio.min()
    contact = (np.array(flags)[100:] & 0x02) != 0
    assert contact.all(), np.flatnonzero(~contact)[:5]
