"""Opening ports (missing, busy, refused, bad baud) and reopening an unplugged one."""

from __future__ import annotations

import os
import socket

import pytest
import serial

from hostsupport import Pty, rfv, wait_for
from hostframes import telemetry_frame
from rfv.errors import RfvError
from rfv.transport import ReconnectingPort, open_port


def test_missing_port(tmp_path):
    with pytest.raises(RfvError, match=r"port /dev/ttyRFV-missing does not exist \(serial ports"):
        open_port("/dev/ttyRFV-missing")
    r = rfv("record", "--port", "/dev/ttyRFV-missing", "-o", str(tmp_path / "x.mcap"))
    assert r.returncode == 2
    assert r.stderr.startswith("rfv record: port /dev/ttyRFV-missing does not exist")
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "x.mcap").exists()


def test_busy_port(pty_pair, tmp_path):
    held = open_port(pty_pair.name)
    try:
        with pytest.raises(RfvError, match="is busy: another program has it open"):
            open_port(pty_pair.name)
        r = rfv("record", "--port", pty_pair.name, "-o", str(tmp_path / "x.mcap"))
        assert r.returncode == 2 and "is busy" in r.stderr and "Traceback" not in r.stderr
    finally:
        held.close()
    open_port(pty_pair.name).close()  # free again once the holder closed it


def test_bad_baud_rates(pty_pair, tmp_path):
    for bad in ("0", "fast", "-9600", "99999999"):
        r = rfv("record", "--port", pty_pair.name, "--baud", bad, "-o", str(tmp_path / "x.mcap"))
        assert r.returncode == 2 and "baud rate" in r.stderr and "Traceback" not in r.stderr
    with pytest.raises(RfvError, match="baud rate 10 is outside"):
        open_port(pty_pair.name, 10)


def test_socket_nobody_listening():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with pytest.raises(RfvError, match="nothing is listening at socket://127.0.0.1"):
        open_port(f"socket://127.0.0.1:{port}")


def test_loop_url_carries_bytes():
    p = ReconnectingPort("loop://")
    frame = telemetry_frame(7)
    p.serial.write(frame)
    buf = bytearray()
    while len(buf) < len(frame):
        buf += p.read()
    assert bytes(buf) == frame and p.receive_ns > 0
    p.close()
    assert [e.kind for e in p.events] == ["opened", "closed"]


def test_unplugged_pty_is_reopened_at_its_stable_path(tmp_path):
    """The pty behind a stable symlink disappears (master closed) and a new one appears."""
    link = tmp_path / "ttyRFV"
    first = Pty()
    os.symlink(first.name, link)
    events = []
    port = ReconnectingPort(str(link), on_event=events.append, retry_interval=0.05)
    first.release_slave()
    os.write(first.master, b"abc")
    buf = b""
    while len(buf) < 3:
        buf += port.read()
    assert buf == b"abc"
    first.close()  # unplug
    wait_for(lambda: port.read() == b"" and not port.connected, 5, "loss noticed")
    assert events[-1].kind == "lost"
    for _ in range(5):
        port.read()  # retries fail: the path points at a pty that is gone
    assert not port.connected
    second = Pty()
    tmp = tmp_path / "ttyRFV.new"
    os.symlink(second.name, tmp)
    os.replace(tmp, link)  # plug back in: the same path, a new device
    try:
        wait_for(lambda: port.read() is not None and port.connected, 5, "reopen")
        second.release_slave()
        os.write(second.master, b"xyz")
        buf = b""
        while len(buf) < 3:
            buf += port.read()
        assert buf == b"xyz"
        kinds = [e.kind for e in events]
        assert kinds == ["opened", "lost", "reopened"]
        assert events[2].gap_s > 0 and events[2].gap_s == pytest.approx(
            (events[2].t_ns - events[1].t_ns) / 1e9, abs=0.01)
    finally:
        port.close()
        second.close()


def test_pyserial_error_on_unplug_is_not_raised_to_the_reader(pty_pair):
    port = ReconnectingPort(pty_pair.name, retry_interval=10)
    pty_pair.close()
    assert port.read() == b""  # no serial.SerialException escapes
    assert not port.connected and port.events[-1].kind == "lost"
    assert isinstance(port.events[-1].detail, str) and port.events[-1].detail
    assert port.write(b"x") == 0
    port.close()
    assert serial.VERSION  # pyserial is what opened it


def test_read_waits_at_most_the_time_asked():
    """read(wait=...) shorter than the read timeout bounds that read (the last read before a
    recording's --duration ends), and the port keeps its own timeout for the next reads."""
    port = ReconnectingPort("loop://", timeout=0.05)
    ser = port.serial
    seen = []
    plain_read = ser.read

    def spy(n=1):
        seen.append(ser.timeout)
        return plain_read(n)

    ser.read = spy
    try:
        assert port.read(wait=0.004) == b""
        assert port.read() == b""
        assert port.read(wait=1.0) == b""  # longer than the timeout: the timeout
        assert port.read(wait=-0.01) == b""  # the deadline has passed: do not wait
        assert seen == [0.004, 0.05, 0.05, 0.0]
        assert ser.timeout == 0.05
        ser.write(b"abc")
        assert port.read(wait=0.004) == b"abc"
    finally:
        port.close()


def test_socket_read_takes_everything_waiting_in_one_call():
    """pyserial's socket:// in_waiting says only readable (1) or not: a read returns all the bytes
    the socket holds, not 2 of them, so a recording over a socket keeps up with the board."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    port = ReconnectingPort(f"socket://127.0.0.1:{server.getsockname()[1]}", timeout=0.5)
    conn, _ = server.accept()
    try:
        data = bytes(range(256)) * 20  # 5120 bytes
        conn.sendall(data)
        wait_for(lambda: _socket_holds(port, len(data)), 5, "bytes in the socket")
        got = port.read(65536)
        assert got == data  # one call: everything waiting
        assert port.read(100, wait=0.01) == b""
        conn.sendall(b"\x7e" * 300)
        assert port.read(100) + port.read(100, wait=0.2) + port.read(100, wait=0.2) == b"\x7e" * 300
    finally:
        port.close()
        conn.close()
        server.close()


def _socket_holds(port, n: int) -> bool:
    import select
    sock = port._serial._socket
    if not select.select([sock], [], [], 0)[0]:
        return False
    return len(sock.recv(n, socket.MSG_PEEK)) >= n
