"""Start-up cost of the everyday commands on a small input, against `python3 -c pass` measured
in the same run (interleaved, median of N): decode of a 9.6 kB vector, stats and export of a
2.9 kB capture, record of 0.01 s from a loopback URL, replay --to-port of that capture.
Goal: each within 0.15 s of the baseline. Prints; asserts nothing about time."""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time

import pytest

from hostframes import stream_bytes
from hostsupport import REPO, RFV_MAIN, rfv_env

RUNS = 7
GOAL_S = 0.15


def _time(cmd, env, cwd) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    took = time.perf_counter() - t0
    assert r.returncode == 0, (cmd, r.stderr)
    return took


@pytest.mark.slow
def test_bench_startup(tmp_path):
    from rfv.capture import CaptureWriter

    cap = tmp_path / "small.mcap"
    with CaptureWriter(str(cap)) as w:
        data = stream_bytes(90)  # 2880 bytes: a small input (and within loop://'s 4 kB queue)
        for k in range(0, len(data), 320):
            w.write_raw(time.time_ns(), data[k:k + 320])
    env = rfv_env()
    vector = str(REPO / "protocol" / "vectors" / "angle_wrap.bin")
    commands = {
        "python3 -c pass": [sys.executable, "-c", "pass"],
        "decode": [sys.executable, "-c", RFV_MAIN, "decode", vector, "-o", str(tmp_path / "d.csv")],
        "stats": [sys.executable, "-c", RFV_MAIN, "stats", str(cap)],
        "export .csv": [sys.executable, "-c", RFV_MAIN, "export", str(cap), "-o", str(tmp_path / "e.csv")],
        "export .mat": [sys.executable, "-c", RFV_MAIN, "export", str(cap), "-o", str(tmp_path / "e.mat")],
        "record 0.01 s": [sys.executable, "-c", RFV_MAIN, "record", "--port", "loop://", "-o",
                          str(tmp_path / "r.mcap"), "--duration", "0.01", "--quiet"],
        "replay --to-port": [sys.executable, "-c", RFV_MAIN, "replay", str(cap), "--to-port", "loop://",
                             "--speed", "0"],
    }
    times = {k: [] for k in commands}
    for _ in range(RUNS):
        for name, cmd in commands.items():  # interleaved: load changes hit every command alike
            for f in ("d.csv", "e.csv", "e.mat", "r.mcap"):
                (tmp_path / f).unlink(missing_ok=True)
            times[name].append(_time(cmd, env, REPO))
    base = statistics.median(times["python3 -c pass"])
    print(f"\nload average {os.getloadavg()}; median of {RUNS} runs")
    print(f"{'python3 -c pass':18s} {base:.3f} s")
    for name in list(commands)[1:]:
        med = statistics.median(times[name])
        print(f"{name:18s} {med:.3f} s  baseline + {med - base:.3f} s  "
              f"({'within' if med - base <= GOAL_S else 'over'} the {GOAL_S} s goal)")
