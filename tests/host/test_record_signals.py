"""Signals at random points of the capture writer: after Ctrl-C or SIGTERM (and a second one
during close) the file is properly closed and the official `mcap` reader reads it; after
SIGKILL `rfv repair` makes a file the official make_reader reads."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from mcap.exceptions import McapError
from mcap.reader import make_reader

from hostframes import stream_bytes
from hostsupport import REPO, record_bytes, rfv_env
from rfv.capture import read_capture, topics
from rfv.cli import main as rfv_main


def _official_messages(path) -> int:
    with open(path, "rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages())


# Runs in its own process (a signal that escaped the test would end pytest): writes captures
# while SIGINT or SIGTERM (raising KeyboardInterrupt, as rfv's handlers do) come at random
# points, a second one while the file is being closed; prints the reads written per file.
WRITER_UNDER_SIGNALS = r"""
import json, random, signal, sys, threading, time
from hostframes import stream_bytes
from rfv.capture import CaptureWriter
from rfv.protocol.stream import StreamDecoder

def interrupt(signum, frame):
    raise KeyboardInterrupt

out = sys.argv[1]
rng = random.Random(12)
data = stream_bytes(3000)
main = threading.main_thread().ident
for s in (signal.SIGINT, signal.SIGTERM):
    signal.signal(s, interrupt)

def second_signal(fire, delay, sig):
    fire.wait()
    time.sleep(delay)
    signal.pthread_kill(main, sig)

written = {}
for i in range(40):
    sig = rng.choice([signal.SIGINT, signal.SIGTERM])
    path = f"{out}/s{i}.mcap"
    w = CaptureWriter(path, flush_interval=rng.choice([0.0, 0.002, 0.02]), fsync=False,
                      chunk_size=rng.choice([2048, 512 * 1024]))
    dec = StreamDecoder()
    # to the main thread, as the kernel delivers them to a single-threaded recorder
    first = threading.Timer(rng.uniform(0.005, 0.06), signal.pthread_kill, (main, sig))
    # The second signal's thread is started here and only waits for `fire`: started in the
    # handler, its own start-up could be cut by the signal it sends (a KeyboardInterrupt inside
    # Thread.start, a fault of this harness, not of the writer).
    fire = threading.Event()
    second = threading.Thread(target=second_signal, args=(fire, rng.uniform(0.0, 0.004), sig))
    second.start()
    first.start()
    n = 0
    try:
        try:
            k, t = 0, 1_700_000_000_000_000_000
            while True:
                piece = data[k:k + 320] or data[:320]
                k = (k + 320) % len(data)
                t += 20_000_000
                w.write_raw(t, piece)
                w.write_frames(t, dec.feed(piece))
                n += 1
        except KeyboardInterrupt:
            fire.set()  # a second Ctrl-C while the file is being closed
            w.close()
            second.join()
            time.sleep(0.02)  # let it be delivered here
    except KeyboardInterrupt:
        second.join()
        time.sleep(0.02)
    first.cancel()
    w.close()  # a no-op unless the second signal cut close() short (it must not have)
    written[path] = n
print(json.dumps(written))
"""


def test_signals_at_random_points_of_the_writer_leave_a_closed_file(tmp_path):
    env = rfv_env()
    env["PYTHONPATH"] = os.pathsep.join([str(REPO / "tests" / "support"), env["PYTHONPATH"]])
    r = subprocess.run([sys.executable, "-c", WRITER_UNDER_SIGNALS, str(tmp_path)],
                       capture_output=True, text=True, timeout=300, env=env, cwd=REPO)
    assert r.returncode == 0, r.stderr
    written = json.loads(r.stdout)
    assert len(written) == 40
    for path, n in written.items():
        cap = read_capture(path)
        assert cap.state == "complete", (path, cap.notice())
        assert cap.counts[topics.RAW] in (n, n + 1)  # + the read the signal came after
        assert _official_messages(path) == sum(cap.counts.values())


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
