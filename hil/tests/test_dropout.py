"""Radio dropouts on the simulated board: time and loss right after them.

The board streams single Telemetry frames (8-bit seq, 16-bit t_board); the radio drops every byte
for 0.7 s or 8.0 s (rfv.sil.radio.LinkFaults). The host receive clock (the simulated time a byte
reached the laptop, plus up to 50 ms of latency) resolves the wraps: every sample after the gap
must be the very sample a lossless run of the same seed delivers at that board time, and the
samples lost are counted exactly. Without the host clock, a gap longer than the board clock's
wrap (6.5536 s) is flagged unresolved, never guessed.
"""

from __future__ import annotations

import numpy as np
import pytest

from rfv.protocol import bulk
from rfv.sil import scenarios
from rfv.sil.board import SimBoard
from rfv.sil.radio import LinkFaults

PERIOD = 0.002


def run(scenario: str, duration: float, windows, seed: int = 3, reads: list | None = None):
    """(port bytes, host_time(offsets) -> s) of a run; host time = arrival + 0..50 ms latency.
    `reads`: filled with (host time [s], bytes) per delivery (a recorder's reads)."""
    cfg = scenarios.get(scenario).board_config(seed=seed, link_faults=LinkFaults(loss_windows=windows))
    board = SimBoard(cfg)
    rng = np.random.default_rng(seed)
    data, starts, times = bytearray(), [], []
    try:
        for _ in range(int(round(duration / PERIOD))):
            out = board.step()
            if out:
                starts.append(len(data))
                times.append(board.t + rng.uniform(0.0, 0.05))
                data += out
                if reads is not None:
                    reads.append((times[-1], out))
    finally:
        board.close()
    starts_a, times_a = np.array(starts), np.maximum.accumulate(np.array(times))

    def host_time(off):
        return times_a[np.clip(np.searchsorted(starts_a, off, side="right") - 1, 0, None)]
    return bytes(data), host_time


FIELDS = ("t_board", "seq", "flags", "wx", "wy", "wz", "sigma_dot", "alpha_dot", "yF_dot",
          "sigma_dot_odom", "gamma")


@pytest.mark.parametrize("scenario, window, duration", [("yaw-kick", (1.0, 1.7), 2.6),
                                                        ("straight-roll", (1.0, 9.0), 10.0)])
def test_dropout_loses_exactly_the_samples_inside_and_keeps_board_time(scenario, window, duration):
    ref_data, _ = run(scenario, duration, [])
    data, host_time = run(scenario, duration, [window])
    ref = bulk.decode_bytes(ref_data).telemetry
    res = bulk.decode_bytes(data, host_time=host_time)
    tab = res.telemetry
    assert res.unresolved_gaps == 0 and (tab["unresolved"] == 0).all()
    # every received sample is the lossless run's sample at the same index (board time, seq and
    # every field equal)
    pos = np.searchsorted(ref["index"], tab["index"])
    assert (ref["index"][pos] == tab["index"]).all()
    for name in FIELDS:
        assert np.array_equal(ref[name][pos], tab[name]), name
    # the gap: exactly the samples of the window are missing, and counted
    missing = len(ref) - len(tab)
    gap = int(np.argmax(tab["lost"]))
    assert res.samples_lost == int(tab["lost"][gap]) == missing
    want = (window[1] - window[0]) / PERIOD
    assert abs(missing - want) <= 2  # frames in flight at the window's edges
    assert tab["t_board"][gap] - tab["t_board"][gap - 1] == pytest.approx((missing + 1) * PERIOD)
    assert tab["t_board"][-1] == pytest.approx(ref["t_board"][-1])
    # the frames lost (seq, Status frames included) match the lossless run's seq numbers
    assert tab["seq"][gap] - tab["seq"][gap - 1] == ref["seq"][pos[gap]] - ref["seq"][pos[gap] - missing - 1]
    assert res.frames_lost == tab["seq"][gap] - tab["seq"][gap - 1] - 1  # the 8-bit counter alone: fewer

    plain = bulk.decode_bytes(data).telemetry  # no host clock: the frames alone
    if window[1] - window[0] < 6.5536:  # within the board clock's wrap: t_board resolves it
        assert np.array_equal(plain["t_board"], tab["t_board"]) and plain["lost"][gap] == missing
    else:  # cannot be told from the frames: said, not guessed
        assert plain["unresolved"][gap] == 1 and plain["lost"][gap] == -1
        assert plain["unresolved"].sum() == 1


def test_capture_across_an_8_s_dropout_exports_every_later_sample_on_its_board_time(tmp_path, capsys):
    """A recording (MCAP, host receive times of every read) across an 8 s dropout: rfv export
    puts every later sample on the board time of the lossless run, and rfv stats counts the
    samples lost exactly."""
    from rfv.capture.writer import CaptureWriter
    from rfv.cli import main as rfv_main
    from rfv.protocol.table import read_table

    reads = []
    data, _ = run("straight-roll", 10.0, [(1.0, 9.0)], reads=reads)
    ref = bulk.decode_bytes(run("straight-roll", 10.0, [])[0]).telemetry
    cap = tmp_path / "dropout.mcap"
    w = CaptureWriter(str(cap), fsync=False)
    t0 = 1_700_000_000_000_000_000
    for t, chunk in reads:
        w.write_raw(t0 + int(t * 1e9), chunk)
    w.close()
    out = tmp_path / "dropout.csv"
    assert rfv_main(["export", str(cap), "-o", str(out)]) == 0
    tab = read_table(out)
    pos = np.searchsorted(ref["index"], tab["index"])
    assert (ref["index"][pos] == tab["index"]).all() and np.array_equal(ref["seq"][pos], tab["seq"])
    np.testing.assert_allclose(tab["t_board"], ref["t_board"][pos], rtol=0, atol=1e-9)  # CSV: 15 digits
    assert tab["t_board"][-1] == pytest.approx(ref["t_board"][-1]) and tab["unresolved"].sum() == 0
    capsys.readouterr()
    assert rfv_main(["stats", str(cap), "--json"]) == 0
    import json
    stats = json.loads(capsys.readouterr().out)
    assert stats["samples_lost"] == len(ref) - len(tab) and stats["unresolved_gaps"] == 0
    assert stats["frames_lost"] >= stats["samples_lost"]
