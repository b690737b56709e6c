"""The simulated board as unforgiving as the real parts: the board's time base (edge stamps with
interrupt latency, the cycle counter's quantisation), and what the firmware must survive."""

import numpy as np

from rfv.sil import scenarios
from rfv.sil.board import SimBoard
from rfv.sil.sensors.timing import BoardClock, BoardTiming


def _roll(v0=1.2, **kw):
    sc = scenarios.get("straight-roll")
    return SimBoard(sc.board_config(initial={"v0": v0, "alpha0": 0.02}, **kw))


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


# ---------------------------------------------------------------------------- the VN-100 at first
from rfv.protocol.stream import decode_all  # noqa: E402
from rfv.sil.sensors.vn100 import CHECKSUM_CRC16, FACTORY_BAUD, Vn100Setup  # noqa: E402


def _kick(duration, **kw):
    b = SimBoard(scenarios.get("yaw-kick").board_config(**kw))
    frames, _ = decode_all(b.run(duration) + b.flush_radio(), mode="plain")
    return b, frames


def _named(frames, name):
    return [f for f in frames if f.name == name]


def test_factory_vn100_at_first_contact_is_found_within_30_ms():
    """A factory VN-100 (115200 baud, port 1) is found and streaming quickly: the baud search
    waits a reply's time at each baud, not the 50 ms write time-out."""
    b, frames = _kick(0.3, seed=7, vn_setup=Vn100Setup())
    tel = _named(frames, "Telemetry")
    first_fresh = next(f.fields["t_board"] for f in tel if f.fields["flags"] & 1)
    assert first_fresh < 0.03, first_fresh


def test_factory_vn100_on_port_2_with_crc16_replies_is_found_and_configured():
    """VN-100 defect: the firmware never wrote register 5 (a factory sensor at 115200 was never
    heard at 921600), accepted only *hh replies (a sensor set to CRC-16 replies was deaf to it)
    and sent its binary output to serial port 1 only (a sensor wired on port 2 never streamed).
    Here the sensor is all three at once: the boot finds it at 115200, switches it to 921600
    (not saved), finds port 2, and the INS is fresh within 0.3 s."""
    b, frames = _kick(1.5, seed=3, vn_setup=Vn100Setup(power_on_baud=FACTORY_BAUD, port=2, checksum=CHECKSUM_CRC16))
    health = _named(frames, "Health")
    assert health, "no Health frame"
    h = health[-1].fields
    assert h["vn_found"] == 1 and h["vn_baud"] == 115200 and h["vn_uart_baud"] == 921600 and h["vn_port"] == 2
    model = b"".join(int(h[k]).to_bytes(4, "little") for k in ("vn_model_a", "vn_model_b", "vn_model_c"))
    assert model.rstrip(b"\0") == b"VN-100T-CR"
    assert b.vn.baud == 921600 and b.vn.saved_baud is None  # switched, not written to flash
    assert b.state()["ins_state"] == 1
    tel = _named(frames, "Telemetry")
    first_fresh = next(f.fields["t_board"] for f in tel if f.fields["flags"] & 1)
    assert first_fresh < 0.3, first_fresh
    assert all(f.fields["flags"] & 1 for f in tel if f.fields["t_board"] > first_fresh + 0.01)


def test_save_ins_config_writes_the_sensor_flash_only_when_asked():
    from rfv.protocol.codec import encode_frame
    from rfv.protocol.generated import CommandCode

    sc = scenarios.get("yaw-kick")
    b = SimBoard(sc.board_config(seed=4, vn_setup=Vn100Setup()))  # from the factory: 115200
    b.run(0.5)
    assert b.vn.baud == 921600  # switched by the boot
    assert b.vn.saved_baud is None
    b.host_write(encode_frame("Command", 1, code=int(CommandCode.SAVE_INS_CONFIG), arg=0))
    out = b.run(0.1)
    acks = _named(decode_all(out, mode="plain")[0], "Ack")
    assert acks and acks[0].fields["result"] == 0
    assert b.vn.saved_baud == 921600 and "VNWNV" in b.vn.commands


def test_a_rate_that_does_not_fit_the_baud_is_refused_with_its_state():
    """800 Hz binary output (38-byte packets: 304 kbit/s) over a 115200-baud link: the firmware
    says RATE_EXCEEDS_BAUD in Status and ins_fault in telemetry instead of retrying a write
    the sensor answers with VNERR 0C."""
    b, frames = _kick(1.2, seed=5, firmware={"ins_baud": 115200}, vn_setup=Vn100Setup())
    status = _named(frames, "Status")
    assert status and status[-1].fields["ins_state"] == 4  # RATE_EXCEEDS_BAUD
    assert _named(frames, "Telemetry")[-1].fields["flags"] & 0x08  # ins_fault
    assert "VNWRG,75" not in " ".join(b.vn.commands)  # never asked the sensor for it
    # a rate that fits at 115200 (divisor 3: 267 Hz) is configured
    b2, frames2 = _kick(1.2, seed=5, firmware={"ins_baud": 115200, "ins_rate_div": 3}, vn_setup=Vn100Setup())
    assert b2.state()["ins_state"] == 1


def test_board_reset_with_a_fault_record_is_reported_in_health():
    """Hang/fault defect on the simulated board: a run that ends in a bus fault resets with the
    fault record kept (CFSR, BFAR, PC, LR) and the reset cause, both in Health after the reset."""
    b, frames = _kick(3.0, seed=6, resets=[(1.5, "BUS_FAULT")])
    health = _named(frames, "Health")
    before = health[:1]  # the first second: the power-on boot
    assert before[0].fields["fault_kind"] == 0 and before[0].fields["reset_flags"] == 0b11  # pin | power_on
    after = health[-1].fields
    assert after["fault_kind"] == 3  # BUS_FAULT
    assert after["fault_cfsr"] == 0x8200 and after["fault_addr"] == 0x60000000
    assert 0x08000000 <= after["fault_pc"] < 0x08200000
    assert after["reset_flags"] == 0b100  # software reset by the fault handler
    assert b.state()["ins_state"] == 1  # the VN-100 kept its power and baud: found at once
