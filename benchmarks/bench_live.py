"""CPU use of `rfv live` ingesting 500 frames/s while redrawing at 30 Hz.

Run: python3 -m pytest benchmarks/bench_live.py -m slow -s
Target: at most 15 % of one core; 10 % on a quiet machine, so a slower one stays under 15 %.
The same `rfv live` process (offscreen Qt, its default window size
rfv.live.window.DEFAULT_SIZE = 1280 x 800 px, 10 s rolling window: 5000 samples per curve once
full, drawn as about one point per pixel) is measured idle (no bytes, the 30 Hz timer running)
and then while a pty delivers 500 telemetry frames/s in 20 ms bursts; CPU = process
user+system time / wall time, from /proc/PID/stat, after the window has filled.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

from hostframes import FrameSender, telemetry_frame
from hostsupport import Pty, rfv_start

TICK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime, stime


def measure(pid: int, seconds: float) -> float:
    c0, t0 = cpu_seconds(pid), time.monotonic()
    time.sleep(seconds)
    return (cpu_seconds(pid) - c0) / (time.monotonic() - t0)


@pytest.mark.slow
def test_live_cpu_at_500_frames_per_second():
    pty = Pty()
    proc = rfv_start("live", "--port", pty.name, "--window", "10", "--duration", "40")
    try:
        time.sleep(5.0)  # imports, window creation
        assert proc.poll() is None, proc.communicate()
        pty.release_slave()
        idle = measure(proc.pid, 5.0)
        sender = FrameSender(pty.master)
        sender.start()
        time.sleep(11.0)  # fill the 10 s window
        busy = measure(proc.pid, 10.0)
        sent = len(sender.sent)
        sender.stop()
    finally:
        proc.terminate()
        stdout, _ = proc.communicate(timeout=30)
        pty.close()
    from rfv.live.window import DEFAULT_SIZE
    print(f"\nrfv live, {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]} px, 10 s window, 30 Hz redraw: idle {100 * idle:.1f} % of one core; "
          f"ingesting 500 frames/s {100 * busy:.1f} % of one core "
          f"({busy / max(idle, 1e-3):.1f} x idle; target <= 15 %); {sent} frames sent; "
          f"load average {os.getloadavg()[0]:.2f}")


class _PrebuiltSender(threading.Thread):
    """500 telemetry frames/s in 20 ms bursts of 10 from frames encoded beforehand, so the
    sender in this process costs next to nothing (encoding a frame costs ~60 us)."""

    def __init__(self, fd: int):
        super().__init__(daemon=True)
        self.fd = fd
        self.halt = threading.Event()
        self.frames = [telemetry_frame(j) for j in range(4096)]
        self.sent = 0

    def run(self) -> None:
        nxt, i = time.monotonic(), 0
        while not self.halt.is_set():
            os.write(self.fd, b"".join(self.frames[(i + k) % 4096] for k in range(10)))
            i += 10
            self.sent = i
            nxt += 0.02
            self.halt.wait(max(0.0, nxt - time.monotonic()))


class _NullRecorder:
    """A recorder that writes nothing: the window then decodes frame by frame (its path while
    recording), without the cost of writing."""

    def __init__(self):
        from rfv.capture.stream_table import TelemetryAccumulator
        self.telemetry_rows = TelemetryAccumulator().feed

    def write_raw(self, *args) -> None:
        pass

    def write_frames(self, *args) -> None:
        pass

    def maybe_flush(self) -> None:
        pass


def _full_redraws(w) -> None:
    """Make every redraw of `w` reduce the whole visible window again (no bins kept from the
    last redraw, and a redraw even without new samples): the drawing cost before the
    incremental decimation, for the ratio."""
    redraw = w._redraw

    def full():
        ds = w._decimator.ds
        w._decimator.reset()
        w._decimator.ds = ds
        w._drawn_key = None
        redraw()
    w._redraw = full


@pytest.mark.slow
def test_live_cpu_split_ingest_and_redraw():
    """The same window in this process (offscreen), reading a pty at 500 frames/s: with the
    redraw timer stopped (ingest only: read, decode, table, ring buffer), once frame by frame
    (rfv.protocol.stream, as while recording) and once block by block (rfv.protocol.block,
    the window's path), then block ingest redrawing at 30 Hz, incrementally (the window's
    path) and reducing the whole window every redraw; process CPU time over wall time,
    measured over 8 s after the 10 s window has filled. The heap is frozen as `rfv live`
    freezes it (rfv.live.window.freeze_startup_heap)."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from pyqtgraph.Qt import QtCore, QtWidgets

    from rfv.live import open_live_window
    from rfv.live.window import freeze_startup_heap
    from rfv.transport import ReconnectingPort

    results = {}
    modes = ("ingest only, frame by frame", "ingest only, blocks", "blocks + 30 Hz redraw",
             "blocks + 30 Hz full redraw")
    for mode in modes:
        pty = Pty()
        port = ReconnectingPort(pty.name)
        w = open_live_window(port, window_s=10.0,
                             recorder=_NullRecorder() if "frame by frame" in mode else None)
        freeze_startup_heap()
        app = QtWidgets.QApplication.instance()
        if "redraw" not in mode:
            w._timer.stop()
        if "full redraw" in mode:
            _full_redraws(w)
        pty.release_slave()
        sender = _PrebuiltSender(pty.master)
        sender.start()
        mark = {}

        def start():
            mark["c"], mark["t"] = time.process_time(), time.monotonic()

        def stop():
            mark["cpu"] = (time.process_time() - mark["c"]) / (time.monotonic() - mark["t"])
            app.quit()
        QtCore.QTimer.singleShot(11000, start)  # after the 10 s window has filled
        QtCore.QTimer.singleShot(19000, stop)
        app.exec()
        sender.halt.set()
        sender.join(timeout=5)
        frames = w.decoder.frames
        w.close()
        port.close()
        pty.close()
        assert frames >= sender.sent - 100, (frames, sender.sent)  # the window kept up
        results[mode] = mark["cpu"]
    a, b = results["ingest only, frame by frame"], results["ingest only, blocks"]
    redraw = results["blocks + 30 Hz redraw"] - b
    full = results["blocks + 30 Hz full redraw"] - b
    print("\nin-process split: " + ", ".join(f"{k} {100 * v:.1f} % of one core" for k, v in results.items())
          + f"; block ingest / frame-by-frame ingest = {b / a:.2f}; redraw alone {100 * redraw:.1f} %"
          f" (full redraws {100 * full:.1f} %, ratio {redraw / max(full, 1e-3):.2f});"
          f" load average {os.getloadavg()[0]:.2f}")
