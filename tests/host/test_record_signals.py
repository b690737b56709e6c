"""Signals at random points of the capture writer: after Ctrl-C or SIGTERM (and a second one
during close) the file is properly closed and the official `mcap` reader reads it; after
SIGKILL `rfv repair` makes a file the official make_reader reads."""

from __future__ import annotations

import os
import random
import signal
import threading
import time

import pytest
from mcap.exceptions import McapError
from mcap.reader import make_reader

from hostframes import stream_bytes
from hostsupport import record_bytes
from rfv.capture import CaptureWriter, read_capture, topics
from rfv.cli import main as rfv_main
from rfv.protocol.stream import StreamDecoder


def _official_messages(path) -> int:
    with open(path, "rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages())


def _interrupt(sig: int) -> None:
    raise KeyboardInterrupt  # Ctrl-C's behaviour, and what rfv's SIGTERM handler raises


def test_signals_at_random_points_of_the_writer_leave_a_closed_file(tmp_path):
    rng = random.Random(12)
    data = stream_bytes(3000)
    pid = os.getpid()
    old = {s: signal.signal(s, lambda n, f: _interrupt(n)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        for i in range(40):
            sig = rng.choice([signal.SIGINT, signal.SIGTERM])
            path = tmp_path / f"s{i}.mcap"
            w = CaptureWriter(str(path), flush_interval=rng.choice([0.0, 0.002, 0.02]), fsync=False,
                              chunk_size=rng.choice([2048, 512 * 1024]))
            dec = StreamDecoder()
            first = threading.Timer(rng.uniform(0.005, 0.06), os.kill, (pid, sig))
            second = threading.Timer(rng.uniform(0.0, 0.004), os.kill, (pid, sig))
            first.start()
            written = 0
            try:
                try:
                    k, t = 0, 1_700_000_000_000_000_000
                    while True:
                        piece = data[k:k + 320] or data[:320]
                        k = (k + 320) % len(data)
                        t += 20_000_000
                        w.write_raw(t, piece)
                        w.write_frames(t, dec.feed(piece))
                        written += 1
                except KeyboardInterrupt:
                    second.start()  # a second Ctrl-C while the file is being closed
                    w.close()
                    second.join()
                    time.sleep(0.02)  # let it be delivered here
            except KeyboardInterrupt:
                second.join()
                time.sleep(0.02)
            finally:
                first.cancel()
                second.cancel()
            w.close()  # if the second signal cut close() short (it must not have)
            cap = read_capture(path)
            assert cap.state == "complete", (i, cap.notice())
            assert cap.counts[topics.RAW] in (written, written + 1)
            assert _official_messages(path) == sum(cap.counts.values())
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def test_repair_makes_a_killed_recording_readable_by_the_official_reader(tmp_path, capsys):
    data = stream_bytes(3000)
    path = tmp_path / "killed.mcap"
    w = record_bytes(path, data, close=False, flush_interval=0.0)
    w.flush()  # what was on disk when SIGKILL came: chunks, no summary ...
    with open(path, "ab") as f:
        f.write(b"\x06" + (5000).to_bytes(8, "little") + b"\x00" * 100)  # ... and a torn chunk
    with pytest.raises(McapError):  # the official make_reader needs the footer
        _official_messages(path)
    before = read_capture(path, keep=(topics.TELEMETRY,))
    assert before.state == "truncated"
    out = tmp_path / "killed.repaired.mcap"
    assert rfv_main(["repair", str(path)]) == 0
    printed = capsys.readouterr()
    assert str(out) in printed.out
    after = read_capture(out, keep=(topics.TELEMETRY,))
    assert after.state == "complete" and after.closed
    assert after.raw.data == before.raw.data == data
    assert after.messages[topics.TELEMETRY] == before.messages[topics.TELEMETRY]
    assert after.metadata == before.metadata and after.link_events == before.link_events
    assert _official_messages(out) == sum(before.counts.values())
    # the rule of every output: no overwrite without --overwrite, never the input
    assert rfv_main(["repair", str(path)]) == 2
    assert "exists (use --overwrite" in capsys.readouterr().err
    assert rfv_main(["repair", str(path), "-o", str(path), "--overwrite"]) == 2
    assert "is also the input" in capsys.readouterr().err
