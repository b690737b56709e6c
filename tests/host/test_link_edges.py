"""Edges of a link a recording lives with: the port gone at the end, a different (or restarted)
board behind a reused port path, replay into a port nobody reads."""

from __future__ import annotations

import os
import signal

from hostframes import PERIOD, stream_bytes, telemetry_fields
from hostsupport import Pty, record_bytes, rfv_start, send_paced, wait_for
from rfv.capture import CaptureWriter, read_capture
from rfv.capture.analysis import capture_stats, decode_capture
from rfv.capture.continuity import RESTART_BIT as RESTART, BoardContinuity
from rfv.cli import main as rfv_main
from rfv.protocol.codec import encode_frame
from rfv.protocol.stream import StreamDecoder
from rfv.transport.events import LinkEvent

T0 = 1_700_000_000_000_000_000


def test_stats_counts_the_port_gone_up_to_the_end(tmp_path):
    path = tmp_path / "gone.mcap"
    w = CaptureWriter(str(path))
    w.write_event(LinkEvent("opened", T0, "p"))
    data = stream_bytes(1000)  # 2 s, reads of 10 frames every 20 ms
    for k in range(0, len(data), 320):
        w.write_raw(T0 + k // 320 * 20_000_000, data[k:k + 320])
    w.write_event(LinkEvent("lost", T0 + 2_000_000_000, "p", "device gone"))
    w.write_event(LinkEvent("closed", T0 + 4_300_000_000, "p"))  # stopped 2.3 s later
    w.close()
    cap = read_capture(path)
    s = capture_stats(cap, decode_capture(cap))
    assert s["link_gaps"] == 1 and abs(s["link_gap_s"] - 2.3) < 1e-9


def _frames(start: int, n: int, t_shift: float = 0.0, flags_or: int = 0):
    out = []
    for i in range(start, start + n):
        f = telemetry_fields(i, t_shift)
        f["flags"] |= flags_or if i == start else 0
        out.append(encode_frame("Telemetry", i % 256, **f))
    return StreamDecoder().feed(b"".join(out))


def test_board_continuity_across_a_gap():
    def run(after, gap_s):
        c = BoardContinuity()
        last = T0 + int(499 * PERIOD * 1e9)  # the read that brought frame 499 (t_board 0.998 s)
        assert c.frames(last, _frames(0, 500)) is None
        c.reopened()
        return c.frames(last + int((gap_s + PERIOD) * 1e9), after)  # frame 500 + gap / PERIOD
    # the same board, kept running through a 3 s gap: its clock moved 3 s
    assert run(_frames(500 + 1500, 50), 3.0) is None
    # the same stream, paused (nothing sent during the gap): its clock moved one period
    assert run(_frames(500, 50), 3.0) is None
    # another board (its clock 2 s elsewhere), and a restart (flagged): said
    note = run(_frames(500 + 1500, 50, t_shift=2.0), 3.0)
    assert note and "is not the one before it" in note and "+2.000 s" in note
    note = run(_frames(0, 50, flags_or=RESTART), 3.0)
    assert note and "restarted" in note


def test_recorder_marks_a_different_board_on_a_reused_port_path(tmp_path):
    link = tmp_path / "ttyRFV"
    out = tmp_path / "swap.mcap"
    first = Pty()
    os.symlink(first.name, link)
    proc = rfv_start("record", "--port", str(link), "-o", str(out))
    try:
        wait_for(lambda: out.exists(), 30, "recorder start")
        first.release_slave()
        send_paced(first.master, stream_bytes(200))
        wait_for(lambda: len(read_capture(out).raw.data) == 200 * 32, 20, "first board on disk")
        first.close()
        wait_for(lambda: "lost" in [e.kind for e in read_capture(out).link_events], 20, "loss")
        second = Pty()  # another board on the same path: its clock is 3.3 s ahead of the host's
        os.symlink(second.name, tmp_path / "ttyRFV.new")
        os.replace(tmp_path / "ttyRFV.new", link)
        wait_for(lambda: "reopened" in [e.kind for e in read_capture(out).link_events], 20, "reopen")
        second.release_slave()
        gap = [e for e in read_capture(out).link_events if e.kind == "reopened"][0].gap_s
        jump = int(round((gap + 3.3) / PERIOD))
        send_paced(second.master, stream_bytes(200, start=200 + jump))
        wait_for(lambda: "board" in [e.kind for e in read_capture(out).link_events], 20, "mark")
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    second.close()
    assert "is not the one before it" in err and "(marked in the capture)" in err
    kinds = [e.kind for e in read_capture(out).link_events]
    assert kinds == ["opened", "lost", "reopened", "board", "closed"]
    s = capture_stats(read_capture(out), decode_capture(read_capture(out)))
    assert s["board_changes"] == 1


def test_replay_into_a_port_nobody_reads_is_one_line(tmp_path, capsys):
    path = tmp_path / "r.mcap"
    record_bytes(path, stream_bytes(500))  # 16000 bytes; loop:// holds 4096 unread
    assert rfv_main(["replay", str(path), "--speed", "0", "--to-port", "loop://"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    # 12 whole reads of 320 bytes fit in loop://'s 4096-byte queue; the 13th times out
    assert "writing to loop:// timed out after 3840 of 16000 bytes: nobody is reading" in err
