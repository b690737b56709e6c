"""The small additions to the simulated board's sensors that the firmware tests use
(host/rfv/sil/sensors/*): the fixed-value VN-100 packet and the channel-A-rising capture mode."""

import math

import numpy as np
import pytest

from rfv.sil.sensors.encoder import EncoderPlan, QuadratureEncoder
from rfv.sil.sensors.vn100 import Vn100Sim, binary_packet, parse_binary_packet, vn_crc


def test_binary_packet_layout_and_values():
    pkt = binary_packet(1_500_000_000, (30.0, -5.0, 1.0), (0.1, 0.2, -0.5))
    assert len(pkt) == 38 and pkt[:4] == bytes([0xFA, 0x01, 0x29, 0x00])
    assert vn_crc(pkt[1:]) == 0  # CRC over group..crc is 0 (docs/conventions.md, Hardware)
    d = parse_binary_packet(pkt)
    assert d["time_startup"] == pytest.approx(1.5)
    assert np.degrees(d["ypr"]) == pytest.approx([30.0, -5.0, 1.0], abs=1e-5)
    assert d["omega"] == pytest.approx([0.1, 0.2, -0.5], rel=1e-6)


def test_vn100_sim_records_the_commands_it_received():
    vn = Vn100Sim()
    vn.receive(b"$VNWRG,06,0*6C\r\n$VNWRG,06,0*00\r\n", 0.0)  # the second has a bad checksum
    assert vn.commands == ["VNWRG,06,0"]
    replies = b"".join(d for _, d in vn.deliver(0.01))
    assert replies == b"$VNWRG,06,0*6C\r\n$VNERR,03*72\r\n"


def _count_angle(counts, cpr=1):
    return counts * 2 * math.pi / (4 * cpr)


def test_a_rising_capture_reports_only_channel_a_rising_edges():
    # one wheel, CPR 1 (4 counts/rev), moving up from 0.5 to 9.5 counts then down to 5.2
    enc = QuadratureEncoder(1, 1, 0, capture="a_rising")
    enc.sample([0.0], [_count_angle(0.5)])
    c, (ec, et) = enc.sample([0.0, 1.0], [_count_angle(0.5), _count_angle(9.5)])
    # A rises upwards at counts 4 and 8: the last is 8, crossed at t = 7.5 / 9
    assert c == 9 and ec == 8 and et == pytest.approx(7.5 / 9 * 1e9, abs=1)
    c, (ec, et) = enc.sample([1.0, 2.0], [_count_angle(9.5), _count_angle(5.2)])
    # downwards A rises at 4k + 2 = 6 (the counter is then 5), at t = 1 + 3.5 / 4.3
    assert c == 5 and ec == 5 and et == pytest.approx((1 + 3.5 / 4.3) * 1e9, abs=1)
    c, (ec, et) = enc.sample([2.0, 3.0], [_count_angle(5.2), _count_angle(5.9)])
    assert c == 5 and (ec, et) == (5, pytest.approx((1 + 3.5 / 4.3) * 1e9, abs=1))  # held
    every = QuadratureEncoder(1, 1, 0)
    every.sample([0.0], [_count_angle(0.5)])
    assert every.sample([0.0, 1.0], [_count_angle(0.5), _count_angle(9.5)])[1][0] == 9


def test_capture_mode_is_checked():
    with pytest.raises(ValueError, match="capture"):
        QuadratureEncoder(1024, 1, 0, capture="b_falling")
    enc = QuadratureEncoder(1024, 1, 0, capture="a_rising")
    with pytest.raises(ValueError, match="capture='all'"):
        EncoderPlan(enc, [0.0, 0.002], [0.0, 0.1], None, 1)
