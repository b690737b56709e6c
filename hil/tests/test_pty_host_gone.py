"""A host that stops reading the simulated board's pty (closed its port, or a stopped `rfv
record`): the board's slave end stays open, so no hang-up tells it. Lockstep drops what is unread
after ``stall_s`` and waits for the next host instead of waiting for ever; real time ends at its
duration."""

from __future__ import annotations

import threading
import time

import serial

from hostsupport import wait_for
from rfv.protocol.stream import StreamDecoder
from rfv.sil import runner, scenarios
from rfv.sil.board import SimBoard


def _board():
    return SimBoard(scenarios.get("yaw-kick").board_config(seed=4))


def _start(board, sink, duration, realtime):
    out = {}
    th = threading.Thread(target=lambda: out.update(rep=runner.run(board, sink, duration, realtime=realtime,
                                                                   linger_s=1.0)), daemon=True)
    th.start()
    return th, out


def test_lockstep_waits_for_the_next_host_after_one_stops_reading():
    board, sink = _board(), runner.PtySink()
    sink.stall_s, sink.grace_s = 0.3, 0.0
    first = serial.Serial(sink.path, 230400, timeout=0.01)
    th, out = _start(board, sink, 3.0, realtime=False)
    try:
        got = bytearray()
        wait_for(lambda: got.extend(first.read(4096)) or len(got) > 20_000, 30, "the first host's bytes")
        first.close()  # gone without a word; the board's bytes pile up unread
        wait_for(lambda: sink.hosts_lost == 1, 30, "the board to notice the host has gone")
        assert th.is_alive() and 0 < sink.dropped <= 4096 + 2048  # what was unread, no more
        second = serial.Serial(sink.path, 230400, timeout=0.05)
        rest = bytearray()
        while th.is_alive() or second.in_waiting:
            rest += second.read(4096)
        second.close()
        th.join(30)
    finally:
        sink.close()
        board.close()
    rep = out["rep"]
    assert rep.ticks == 1500 and sink.hosts_lost == 1
    dec = StreamDecoder()
    frames = dec.feed(bytes(rest)) + dec.finish()
    samples = sum(f.batch.count if f.batch is not None else f.name == "Telemetry" for f in frames)
    assert samples > 500  # the second host gets the rest of the run (1.5 s of board time here)
    assert len(got) + len(rest) + sink.dropped >= rep.bytes_out  # every byte read or counted dropped


def test_realtime_run_ends_at_its_duration_when_the_host_has_gone():
    board, sink = _board(), runner.PtySink()
    sink.stall_s, sink.grace_s = 0.3, 0.0
    host = serial.Serial(sink.path, 230400, timeout=0.01)
    host.read(1)
    host.close()  # opened and gone: nothing will read the pty
    t0 = time.monotonic()
    th, out = _start(board, sink, 0.5, realtime=True)
    th.join(60)
    try:
        assert not th.is_alive(), "the real-time run did not end"
        rep = out["rep"]
        assert rep.ticks == 250 and rep.dropped > 0
        assert time.monotonic() - t0 < 60
    finally:
        sink.close()
        board.close()
