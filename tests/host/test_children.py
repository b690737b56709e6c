"""Child processes die with their parent: the simulated board `rfv demo` starts, the physics
worker of `rfv sil`, however the parent ends (SIGTERM, SIGINT, SIGKILL, a crash)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from hostsupport import REPO, record_bytes, rfv_env, rfv_start
from hostframes import stream_bytes

# A parent that starts children the way the package does, prints their pids, then waits (or
# crashes with os.abort, as Qt does on a fatal error).
PARENT = r"""
import os, sys, time
from rfv.cli.demo import _start_board
from rfv.model.params import load_params
from rfv.sil import scenarios
from rfv.sil.physics_worker import PhysicsWorker

sc = scenarios.get("yaw-kick")
board, path = _start_board(None)  # rfv sil --realtime onto a pty, until stopped
pids = [board.pid]
if sys.argv[1] in ("SIGKILL", "abort"):  # the ends no clean-up code sees
    p = load_params(sc.params)
    worker = PhysicsWorker(p, sc.s0(), sc.inputs_for(p), 0.002, 1, 25)
    worker.next_block()  # running
    pids.append(worker.proc.pid)
print(*pids, flush=True)
if sys.argv[1] == "abort":
    sys.stdin.readline()  # the test says when
    os.abort()
time.sleep(300)
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[1][0] != "Z"  # a zombie has ended
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_children_end_when_the_parent_is_killed_or_crashes():
    how = {"SIGTERM": signal.SIGTERM, "SIGINT": signal.SIGINT, "SIGKILL": signal.SIGKILL,
           "abort": None}
    parents = {name: subprocess.Popen([sys.executable, "-c", PARENT, name], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                      env=rfv_env(), cwd=REPO)
               for name in how}
    kids = {}
    try:
        for name, p in parents.items():  # all four start at once (the slow part)
            line = p.stdout.readline()
            assert line.strip(), p.stderr.read()
            kids[name] = [int(x) for x in line.split()]
            assert all(_alive(k) for k in kids[name]), (name, kids[name], [_alive(k) for k in kids[name]])
        for name, sig in how.items():
            if sig is not None:
                parents[name].send_signal(sig)
            else:
                parents[name].stdin.write("go\n")
                parents[name].stdin.flush()
        for p in parents.values():
            p.wait(timeout=30)
        end = time.monotonic() + 30
        while time.monotonic() < end and any(_alive(k) for ks in kids.values() for k in ks):
            time.sleep(0.1)
        left = {name: [k for k in ks if _alive(k)] for name, ks in kids.items()}
        assert left == {name: [] for name in how}
        assert parents["abort"].returncode == -signal.SIGABRT
    finally:
        for p in parents.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        for ks in kids.values():  # our own children's children, by pid, if the test failed
            for k in ks:
                if _alive(k):
                    os.kill(k, signal.SIGKILL)


def test_sigterm_ends_a_command_running_the_qt_window(tmp_path):
    """SIGTERM in the Qt event loop closes the window (a Python exception raised in a Qt slot
    would only be printed and the window would go on)."""
    cap = tmp_path / "r.mcap"
    record_bytes(cap, stream_bytes(10000))  # 20 s at speed 1
    proc = rfv_start("replay", str(cap), "--speed", "1")
    try:
        time.sleep(8)  # starting, or the window up and replaying (a busy machine)
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:  # our own child, by its pid
            proc.kill()
            proc.communicate()
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1] == "rfv replay: terminated" and "Traceback" not in err
    assert out.startswith("replayed ")


def test_physics_child_failure_is_one_error_line():
    """The physics child killed, or its integration raising: the parent gets an RfvError naming
    what happened (one line from rfv sil), not a bare EOFError or the child's traceback."""
    import functools
    import operator

    from rfv.errors import RfvError
    from rfv.model.params import load_params
    from rfv.sil import scenarios
    from rfv.sil.physics_worker import PhysicsWorker

    sc = scenarios.get("yaw-kick")
    p = load_params(sc.params)
    worker = PhysicsWorker(p, sc.s0(), sc.inputs_for(p), 0.002, 1, 25)
    try:
        assert len(worker.next_block()) == 25
        os.kill(worker.proc.pid, signal.SIGKILL)
        worker.proc.join(10)
        with pytest.raises(RfvError, match=rf"physics child process \(pid {worker.proc.pid}\) ended "
                                           r"unexpectedly \(exit code -9\)"):
            for _ in range(100):  # the blocks already in the pipe come first
                worker.next_block()
    finally:
        worker.close()
    bad = functools.partial(operator.truediv, 1.0)  # inputs(t) = 1 / t: raises at t = 0
    worker = PhysicsWorker(p, sc.s0(), bad, 0.002, 1, 25)
    try:
        with pytest.raises(RfvError, match="physics child process failed: ZeroDivisionError: float division by zero"):
            worker.next_block()
    finally:
        worker.close()
