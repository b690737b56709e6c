"""The base install (no extras): decode, record, stats, export and replay --to-port work with
every optional package blocked, and `rfv record` never imports Qt."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from hostframes import stream_bytes
from hostsupport import REPO, Pty, rfv_env, send_paced, wait_for
from rfv.capture import read_capture

BASE_ONLY = str(REPO / "tests" / "support" / "rfv_base_only.py")


def base_only(*args: str, block: bool = True, timeout: float = 60) -> subprocess.CompletedProcess:
    env = rfv_env()
    env["RFV_BLOCK"] = "1" if block else "0"
    return subprocess.run([sys.executable, BASE_ONLY, *args], capture_output=True, text=True,
                          timeout=timeout, env=env, cwd=REPO)


def loaded(proc: subprocess.CompletedProcess) -> list[str]:
    line = [ln for ln in proc.stderr.splitlines() if ln.startswith("loaded: ")][-1]
    return [m for m in line[len("loaded: "):].split(",") if m]


def record(out, data: bytes, block: bool) -> subprocess.CompletedProcess:
    """`rfv record` of `data` sent through a pty at 500 frames/s."""
    pty = Pty()
    env = rfv_env()
    env["RFV_BLOCK"] = "1" if block else "0"
    proc = subprocess.Popen([sys.executable, BASE_ONLY, "record", "--port", pty.name, "-o", str(out),
                             "--duration", "60"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, cwd=REPO)
    try:
        wait_for(lambda: os.path.exists(out) or proc.poll() is not None, 30, "recorder start")
        pty.release_slave()
        send_paced(pty.master, data)
        wait_for(lambda: len(read_capture(out).raw.data) == len(data), 20, "bytes on disk")
        proc.terminate()
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        pty.close()
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    out = tmp_path_factory.mktemp("base") / "run.mcap"
    data = stream_bytes(500, status_every=250)
    r = record(out, data, block=True)
    return out, data, r


def test_record_runs_without_extras(capture):
    out, data, r = capture
    assert r.returncode == 0, r.stderr
    assert f"{len(data)} bytes, 502 frames" in r.stdout  # 500 telemetry + 2 status
    assert "0 CRC failures, 0 frames lost" in r.stdout
    assert loaded(r) == []
    assert read_capture(out).raw.data == data


def test_record_never_imports_qt(tmp_path):
    """Not blocked: everything is installed, and still no Qt module is loaded."""
    r = record(tmp_path / "q.mcap", stream_bytes(100), block=False)
    assert r.returncode == 0, r.stderr
    assert "3200 bytes, 100 frames" in r.stdout
    assert loaded(r) == []  # PySide6, shiboken6, pyqtgraph, matplotlib, sympy: none


def test_decode_stats_export_without_extras(capture, tmp_path):
    out, _, _ = capture
    r = base_only("decode", str(REPO / "protocol" / "vectors" / "angle_wrap.bin"), "-o", str(tmp_path / "a.csv"))
    assert r.returncode == 0, r.stderr
    assert "frames decoded: 300" in r.stdout and loaded(r) == []
    r = base_only("stats", str(out))
    assert r.returncode == 0, r.stderr
    assert "500" in r.stdout and loaded(r) == []
    for ext in ("csv", "npz", "mat"):
        r = base_only("export", str(out), "-o", str(tmp_path / f"t.{ext}"))
        assert r.returncode == 0, r.stderr
        assert (tmp_path / f"t.{ext}").stat().st_size > 0 and loaded(r) == []


def test_replay_to_port_without_extras(capture):
    out, data, _ = capture
    pty = Pty()
    env = rfv_env()
    proc = subprocess.Popen([sys.executable, BASE_ONLY, "replay", str(out), "--to-port", pty.name,
                             "--speed", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, cwd=REPO)
    try:
        got = pty.read_while_running(proc)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        pty.close()
    assert proc.returncode == 0, stderr
    assert got == data
    assert f"wrote {len(data)} bytes" in stdout


def test_window_commands_say_which_extra_is_missing(capture):
    """The commands that need an extra say so in one line, no traceback."""
    out, _, _ = capture
    for args in (["replay", str(out)], ["live", "--port", "loop://"], ["demo"]):
        r = base_only(*args)
        assert r.returncode == 2, (args, r.stderr)
        lines = [ln for ln in r.stderr.splitlines() if not ln.startswith(("loaded: ", "modules: ", "threads: "))]
        assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
        assert "pip install" in lines[0] and "[live]" in lines[0], lines[0]
