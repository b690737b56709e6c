"""A board restart whose flagged batch was lost, fed piece by piece: the incremental tables
(TelemetryAccumulator, the live window) find it from the sample index going back, at any split,
and give exactly the whole stream's telemetry_table (boot segments, t_board, unwrapped angles)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import serial

from rfv.capture.stream_table import TelemetryAccumulator
from rfv.protocol import batch
from rfv.protocol import generated as g
from rfv.protocol.stream import StreamDecoder, decode_all
from rfv.protocol.table import frame_rows, telemetry_table

from rfv_protocol_testkit import telemetry_fields

SAMPLES_PER_BOOT = 700  # 1.4 s: theta1 = -50 rad/s x t turns ~11 times, sigma ~1 time
RESTART = 1 << g.BITS["TelemetryFlags"]["streaming_restarted"]


def reset_stream_with_flagged_batches_lost() -> bytes:
    """Three boots of TelemetryBatch frames (each boot's sample index, seq and t_board from 0);
    the first batch of boots 1 and 2, the one flagged streaming_restarted, is dropped, as a
    reset costs it on an XBee in API mode 1."""
    enc = batch.BatchEncoder(100)
    kept = []
    for boot in range(3):
        frames, seq = [], 0
        for k in range(SAMPLES_PER_BOOT):
            f = telemetry_fields(k)
            if k == 0:
                f["flags"] |= RESTART
            if not enc.add(f, k):
                frames.append(enc.finish(seq))
                seq += 1
                enc.add(f, k)
        frames.append(enc.finish(seq))
        kept += frames if boot == 0 else frames[1:]
    return b"".join(kept)


@pytest.fixture(scope="module")
def stream():
    data = reset_stream_with_flagged_batches_lost()
    frames, dec = decode_all(data, mode="plain")
    want = telemetry_table(**frame_rows(frames))
    assert dec.restarts == 2 and dec.crc_failures == 0
    # the whole-stream table: three boots, each with t_board and the angles from its own start
    starts = np.flatnonzero(np.diff(want["boot"])) + 1
    assert want["boot"][0] == 0 and want["boot"][-1] == 2 and starts.size == 2
    for s in starts:
        assert want["t_board"][s] < 0.25 and want["t_board"][s - 1] > 1.0
        k = round(want["t_board"][s] / 0.002)  # the sample number within its boot
        assert want["theta1"][s] == pytest.approx(telemetry_fields(k)["theta1"], abs=1e-3)
        assert want["sigma"][s] == pytest.approx(telemetry_fields(k)["sigma"], abs=1e-3)
    assert want["theta1"][starts[0] - 1] < -60  # boot 0 unwrapped through ~11 turns
    return data, want


def accumulated(data: bytes, piece: int) -> np.ndarray:
    dec, acc, parts = StreamDecoder("plain"), TelemetryAccumulator(), []
    for k in range(0, len(data), piece):
        frames = dec.feed(data[k:k + piece])
        if frames:
            parts.append(acc.feed(frames))
    frames = dec.finish()
    if frames:
        parts.append(acc.feed(frames))
    return np.concatenate(parts)


PIECES = sorted({*range(1, 41), *range(41, 301, 7), 100, 150, 211, 256, 300, 2048, 10**7})


def test_any_split_gives_the_whole_stream_table(stream):
    data, want = stream
    for piece in PIECES:
        got = accumulated(data, piece)
        assert got.size == want.size, piece
        for name in want.dtype.names:
            np.testing.assert_array_equal(got[name], want[name], err_msg=f"{name}, {piece}-byte pieces")


def test_the_live_window_shows_the_whole_stream_table(stream, qtbot):
    from rfv.live import LiveWindow

    data, want = stream
    port = serial.serial_for_url("loop://", timeout=0.02)
    w = LiveWindow(port, window_s=30.0, history_s=60.0, title="rfv live (test)")
    qtbot.addWidget(w)
    w.show()
    try:
        for k in range(0, len(data), 100):
            port.write(data[k:k + 100])
            qtbot.wait(1)
        qtbot.waitUntil(lambda: w.ring.count == want.size, timeout=20000)
        qtbot.wait(120)
        for column in ("sigma", "theta1", "theta2", "alpha"):
            x, y = w.curve_data(column)
            np.testing.assert_array_equal(x, want["t_board"])
            np.testing.assert_array_equal(y, want[column].astype(float))
        assert not math.isnan(want["t_board"][-1]) and x[-1] < 2.0
    finally:
        w.stop()
