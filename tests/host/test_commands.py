"""Every command end to end: rfv record/stats/export/replay/live as subprocesses, bytes
through pseudo-terminals and a local socket, with unplug, SIGKILL, truncation and bad input."""

from __future__ import annotations

import json
import os
import random
import select
import signal
import threading
import time

import numpy as np
import pytest

from hostframes import PERIOD, FrameSender, stream_bytes
from hostsupport import DroppingServer, Pty, rfv, rfv_env, rfv_start, send_paced, wait_for
from rfv.capture import read_capture
from rfv.protocol.bulk import decode_bytes
from rfv.protocol.table import TELEMETRY_COLUMNS, read_table


def sample_index(table) -> np.ndarray:
    """Which sample i each row is (t_board = i x 2 ms)."""
    return np.rint(table["t_board"] / PERIOD).astype(int)


def start_recording(port: str, out, *extra: str):
    proc = rfv_start("record", "--port", port, "-o", str(out), *extra)
    wait_for(lambda: os.path.exists(out) or proc.poll() is not None, 30, "recorder start")
    assert proc.poll() is None, proc.communicate()
    return proc


def finish(proc, sig=signal.SIGTERM, timeout=30):
    if proc.poll() is None:
        proc.send_signal(sig)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """1000 telemetry + 4 status frames through a pty, frame 300 with a corrupted byte."""
    tmp = tmp_path_factory.mktemp("rec")
    out = tmp / "run.mcap"
    pty = Pty()
    data = bytearray(stream_bytes(1000, status_every=250))
    status_size = len(stream_bytes(250, status_every=250)) - 250 * 32
    bad = 300 * 32 + status_size + 10  # a payload byte of telemetry frame 300
    data[bad] ^= 0x55
    proc = start_recording(pty.name, out, "--duration", "60")
    pty.release_slave()
    send_paced(pty.master, bytes(data))
    wait_for(lambda: len(read_capture(out).raw.data) == len(data), 20, "bytes on disk")
    code, stdout, stderr = finish(proc)
    pty.close()
    return out, bytes(data), code, stdout, stderr


def test_record_keeps_every_byte_and_stops_cleanly_on_sigterm(recorded):
    out, data, code, stdout, stderr = recorded
    assert code == 0, stderr
    assert stdout.startswith("recorded ") and "(stopped)" in stdout
    cap = read_capture(out)
    assert cap.state == "complete"
    assert cap.raw.data == data
    assert [e.kind for e in cap.link_events] == ["opened", "closed"]


def test_stats_figures(recorded):
    out, data, *_ = recorded
    r = rfv("stats", str(out), "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["telemetry_frames"] == 999  # frame 300 failed its CRC
    assert s["status_frames"] == 4
    assert s["crc_failures"] == 1 and s["frames_lost"] == 1
    assert s["period_s"] == pytest.approx(0.002)
    assert s["jitter_median_s"] == pytest.approx(0.0, abs=1e-9)
    assert s["jitter_p999_s"] == pytest.approx(0.0, abs=1e-9)
    assert s["ins_stale_frames"] == 20 and s["ins_stale_s"] == pytest.approx(0.040)
    assert s["wheel_contact_fraction"] == pytest.approx(900 / 999)
    assert s["rate_hz"] == pytest.approx(998 / 1.998)  # received frames over the board span
    assert s["link_gaps"] == 0 and s["bytes"] == len(data)
    text = rfv("stats", str(out))
    assert text.returncode == 0
    assert "CRC failures  1" in text.stdout and "jitter        median 0 us" in text.stdout


@pytest.mark.parametrize("ext", [".csv", ".npz", ".mat"])
def test_export_formats_hold_the_decoded_table(recorded, tmp_path, ext):
    out, data, *_ = recorded
    dest = tmp_path / f"table{ext}"
    r = rfv("export", str(out), "-o", str(dest))
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("wrote 999 samples")
    from rfv.protocol.table import TELEMETRY_DTYPE
    want = decode_bytes(data).telemetry
    dtype = np.dtype([(c, TELEMETRY_DTYPE[c]) for c in TELEMETRY_DTYPE.names]
                     + [("t_host", "<f8")])
    got = read_table(dest, dtype)
    for col in TELEMETRY_COLUMNS:
        if ext == ".csv" and want[col].dtype.kind == "f":
            np.testing.assert_allclose(got[col], want[col], rtol=1e-14, atol=1e-15)
        else:
            np.testing.assert_array_equal(got[col], want[col])
    assert list(sample_index(got)) == [i for i in range(1000) if i != 300]
    assert np.all(np.diff(got["t_host"]) >= 0)
    assert abs(got["t_host"][0] - time.time()) < 600


def test_export_bad_output_and_not_a_capture(recorded, tmp_path):
    out, *_ = recorded
    r = rfv("export", str(out), "-o", str(tmp_path / "t.xlsx"))
    assert r.returncode == 2 and "unknown output format '.xlsx'" in r.stderr
    notes = tmp_path / "notes.mcap"
    notes.write_text("hello")
    for cmd in (["stats", str(notes)], ["export", str(notes), "-o", str(tmp_path / "x.csv")],
                ["replay", str(notes), "--to-port", "loop://"]):
        r = rfv(*cmd)
        assert r.returncode == 2 and "is not an rfv capture" in r.stderr
        assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_truncated_capture_is_read_up_to_the_damage(recorded, tmp_path):
    out, data, *_ = recorded
    whole = out.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole[: len(whole) * 2 // 3])
    r = rfv("stats", str(cut), "--json")
    assert r.returncode in (0, 1)
    assert "warning:" in r.stderr and str(cut) in r.stderr
    if r.returncode == 1:
        assert "is truncated at byte" in r.stderr and "damage: bytes " in r.stderr
    else:
        assert "was not closed" in r.stderr
    s = json.loads(r.stdout)
    assert 0 < s["bytes"] < len(data)
    r = rfv("export", str(cut), "-o", str(tmp_path / "cut.npz"))
    assert (tmp_path / "cut.npz").exists()
    got = read_table(tmp_path / "cut.npz")
    assert list(sample_index(got)) == [i for i in range(len(got) + 1) if i != 300][:len(got)]


def test_sigkill_loses_at_most_the_last_second(tmp_path):
    out = tmp_path / "killed.mcap"
    pty = Pty()
    proc = start_recording(pty.name, out)
    pty.release_slave()
    sender = FrameSender(pty.master)  # 500 frames/s until stopped
    sender.start()
    time.sleep(2.5)
    t_kill = time.monotonic()
    proc.kill()
    proc.wait()
    sender.stop()
    pty.close()
    cap = read_capture(out)  # opens although it has no summary
    assert cap.state in ("unclosed", "truncated")
    got = sample_index(decode_bytes(cap.raw.data).telemetry)
    sent_before = [i for t, i in sender.sent if t <= t_kill - 1.0]
    assert len(sent_before) > 500
    assert list(got) == list(range(len(got)))  # nothing invented, nothing skipped
    assert len(got) >= len(sent_before)
    r = rfv("stats", str(out))
    assert r.returncode in (0, 1)
    assert ("was not closed" in r.stderr) or ("truncated" in r.stderr)


def test_unplugged_pty_is_reopened_and_the_gap_recorded(tmp_path):
    link = tmp_path / "ttyRFV"
    out = tmp_path / "unplug.mcap"
    first = Pty()
    os.symlink(first.name, link)
    proc = start_recording(str(link), out)
    first.release_slave()
    send_paced(first.master, stream_bytes(500))
    wait_for(lambda: len(read_capture(out).raw.data) == 500 * 32, 20, "first half on disk")
    first.close()  # pull the cable
    wait_for(lambda: "lost" in [e.kind for e in read_capture(out).link_events], 20, "loss")
    time.sleep(0.5)
    second = Pty()
    os.symlink(second.name, tmp_path / "ttyRFV.new")
    os.replace(tmp_path / "ttyRFV.new", link)  # plug it back in
    wait_for(lambda: "reopened" in [e.kind for e in read_capture(out).link_events], 20, "reopen")
    second.release_slave()
    send_paced(second.master, stream_bytes(500, start=500))
    wait_for(lambda: len(read_capture(out).raw.data) == 1000 * 32, 20, "second half on disk")
    code, stdout, stderr = finish(proc)
    second.close()
    assert code == 0, stderr
    assert "link lost on" in stderr and "link back on" in stderr
    cap = read_capture(out)
    assert [e.kind for e in cap.link_events] == ["opened", "lost", "reopened", "closed"]
    assert cap.link_events[2].gap_s >= 0.5
    assert list(sample_index(decode_bytes(cap.raw.data).telemetry)) == list(range(1000))
    s = json.loads(rfv("stats", str(out), "--json").stdout)
    assert s["link_gaps"] == 1 and s["link_gap_s"] == pytest.approx(cap.link_events[2].gap_s)
    assert s["frames_lost"] == 0


def test_socket_link_that_drops_and_comes_back(tmp_path):
    server = DroppingServer()
    out = tmp_path / "sock.mcap"
    proc = start_recording(server.url, out)
    try:
        wait_for(lambda: server.conn is not None, 20, "connection")
        server.conn.sendall(stream_bytes(300))
        wait_for(lambda: len(read_capture(out).raw.data) == 300 * 32, 20, "bytes on disk")
        server.drop()
        wait_for(lambda: "lost" in [e.kind for e in read_capture(out).link_events], 20, "loss")
        time.sleep(0.3)
        server.restore()
        wait_for(lambda: server.conn is not None, 20, "reconnection")
        server.conn.sendall(stream_bytes(300, start=300))
        wait_for(lambda: len(read_capture(out).raw.data) == 600 * 32, 20, "second part")
    finally:
        code, stdout, stderr = finish(proc)
        server.close()
    assert code == 0, stderr
    cap = read_capture(out)
    assert [e.kind for e in cap.link_events] == ["opened", "lost", "reopened", "closed"]
    assert "socket disconnected" in cap.link_events[1].detail
    assert list(sample_index(decode_bytes(cap.raw.data).telemetry)) == list(range(600))


def test_wrong_baud_rate_is_detected_and_said(tmp_path, pty_pair):
    """What a 115200 board looks like at 230400: bytes, but never a valid frame."""
    out = tmp_path / "baud.mcap"
    noise = random.Random(3).randbytes(6000)
    proc = start_recording(pty_pair.name, out, "--duration", "60")
    pty_pair.release_slave()
    send_paced(pty_pair.master, noise)
    wait_for(lambda: len(read_capture(out).raw.data) == len(noise), 20, "noise on disk")
    code, stdout, stderr = finish(proc)
    assert code == 0
    assert "no valid frames in" in stderr and "wrong baud rate? try --baud 115200" in stderr
    r = rfv("stats", str(out))
    assert r.returncode == 2
    assert r.stderr.startswith(f"rfv stats: {out}: no valid frames in 6000 bytes: wrong baud")
    assert "recorded at 230400 baud" in r.stderr


def test_replay_to_port_writes_the_bytes_with_their_timing(recorded, pty_pair):
    out, data, *_ = recorded
    got = bytearray()
    arrivals = []
    proc = rfv_start("replay", str(out), "--to-port", pty_pair.name, "--speed", "2")
    while proc.poll() is None or select.select([pty_pair.master], [], [], 0.2)[0]:
        if select.select([pty_pair.master], [], [], 0.05)[0]:
            got += os.read(pty_pair.master, 65536)
            arrivals.append(time.monotonic())
    stdout, stderr = proc.communicate()
    assert proc.returncode == 0, stderr
    assert bytes(got) == data
    recorded_span = read_capture(out).duration_s
    # original timing at speed 2: the bytes cannot arrive faster than half the recorded span
    assert arrivals[-1] - arrivals[0] >= 0.9 * recorded_span / 2
    assert stdout.startswith(f"wrote {len(data)} bytes")


def test_replay_through_the_live_window(recorded, output_dir):
    out, *_ = recorded
    png = output_dir / "replay_window.png"
    png.unlink(missing_ok=True)
    r = rfv("replay", str(out), "--speed", "0", "--exit-at-end", "--screenshot", str(png))
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("replayed ") and "1003 frames, 1 CRC failures, 1 frames lost" \
        in r.stdout
    assert png.stat().st_size > 20000


def test_live_records_while_plotting(tmp_path, pty_pair, output_dir):
    out = tmp_path / "live.mcap"
    png = output_dir / "live_cli.png"
    proc = rfv_start("live", "--port", pty_pair.name, "--record", str(out), "--window", "2",
                     "--duration", "4", "--screenshot", str(png))
    wait_for(lambda: out.exists() or proc.poll() is not None, 30, "live start")
    pty_pair.release_slave()
    send_paced(pty_pair.master, stream_bytes(750, status_every=250))
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert "753 frames, 0 CRC failures, 0 frames lost" in stdout
    cap = read_capture(out)
    assert cap.state == "complete" and cap.counts["/rfv/telemetry"] == 750
    assert png.stat().st_size > 20000


def test_live_without_a_display_says_so(pty_pair):
    import subprocess
    import sys
    from hostsupport import RFV_MAIN, REPO
    env = rfv_env()
    env.pop("QT_QPA_PLATFORM")
    r = subprocess.run([sys.executable, "-c", RFV_MAIN, "live", "--port", pty_pair.name],
                       capture_output=True, text=True, env=env, cwd=REPO, timeout=60)
    assert r.returncode == 2 and r.stderr.startswith("rfv live: no display")


def test_record_to_a_full_disk_says_so_and_keeps_what_it_wrote(tmp_path, pty_pair):
    import subprocess
    mnt = tmp_path / "tiny"
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs",
                                            str(mnt)], capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root); test_capture's fault injection "
                    "covers the writer")
    try:
        out = mnt / "full.mcap"
        proc = start_recording(pty_pair.name, out)
        pty_pair.release_slave()
        data = stream_bytes(10000)  # 20 s at 500 frames/s: the disk is full after a few
        stop = threading.Event()

        def send():
            for k in range(0, len(data), 3200):  # 500 frames/s, until the recorder is gone
                if stop.is_set():
                    return
                send_paced(pty_pair.master, data[k:k + 3200])
        sender = threading.Thread(target=send, daemon=True)
        sender.start()
        stdout, stderr = proc.communicate(timeout=60)  # it stops by itself when the disk fills
        code = proc.returncode
        stop.set()
        sender.join(timeout=5)
        assert code == 2
        assert stderr.startswith(f"rfv record: writing {out} failed: No space left on device")
        assert "Traceback" not in stderr
        cap = read_capture(out)
        assert cap.state in ("truncated", "unclosed")
        assert len(cap.raw.data) >= 320 and data.startswith(cap.raw.data)
        assert "kept " in stderr and "bytes up to the last flush" in stderr
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


def test_record_to_an_unwritable_path(tmp_path, pty_pair):
    r = rfv("record", "--port", pty_pair.name, "-o", str(tmp_path / "no" / "dir" / "x.mcap"))
    assert r.returncode == 2
    assert r.stderr.startswith("rfv record: cannot write ") and "No such file" in r.stderr
    open_again = rfv("record", "--port", pty_pair.name, "-o", str(tmp_path / "ok.mcap"),
                     "--duration", "0.2")
    assert open_again.returncode == 0  # the failed run released the port


def test_short_recording_is_decoded_into_the_json_channels(tmp_path):
    """A recording shorter than the decoder's mode-detection window (1200 bytes): its frames are
    decoded at the end of input and reach /rfv/telemetry and /rfv/status like a long one's."""
    out = tmp_path / "short.mcap"
    pty = Pty()
    data = stream_bytes(20, status_every=10)  # 20 telemetry + 2 status frames, < 1200 bytes
    assert len(data) < 1200
    proc = start_recording(pty.name, out, "--duration", "60")
    pty.release_slave()
    send_paced(pty.master, data)
    wait_for(lambda: len(read_capture(out).raw.data) == len(data), 20, "bytes on disk")
    code, stdout, stderr = finish(proc)
    pty.close()
    assert code == 0, stderr
    cap = read_capture(out)
    assert cap.raw.data == data
    assert cap.counts["/rfv/telemetry"] == 20 and cap.counts["/rfv/status"] == 2
    from rfv.protocol.stream import StreamDecoder
    dec = StreamDecoder()
    want = [f.seq for f in dec.feed(data) + dec.finish() if f.name == "Status"]
    assert [json.loads(m[2])["seq"] for m in cap.messages["/rfv/status"]] == want and len(want) == 2
    assert "22 frames" in stdout
