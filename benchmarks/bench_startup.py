"""Start-up cost of the everyday commands on a small input, against `python3 -c pass` measured
in the same run (interleaved, median of N): decode of a 9.6 kB vector, stats and export of a
2.9 kB capture, record of 0.01 s from a loopback URL (nothing arrives: a recording imports
numpy with its first telemetry, for the table rows of its JSON channels, about the reference
figure below once), replay --to-port of that capture,
`rfv --version` and `rfv --help`; decode also through the installed `rfv` console script when
there is one next to the interpreter. Importing numpy (with one OpenBLAS thread, as those
commands run it) is printed as a reference: the commands that make arrays (decode, stats,
export) cannot start faster than it.
Goal: each within 0.15 s of the baseline (and within 0.08 s on a quiet machine, so that a
slower or loaded one stays within 0.15 s). Prints; asserts nothing about time.

The commands run with a bytecode cache, as an installed package does (pip compiles the
package at install; a source checkout writes __pycache__ on first use): the cache goes to a
temporary PYTHONPYCACHEPREFIX, filled by one untimed round, so the figures do not depend on an
environment that sets PYTHONDONTWRITEBYTECODE (compiling rfv's sources anew on every run
costs about 0.1 s more).
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hostframes import stream_bytes
from hostsupport import REPO, RFV_MAIN, rfv_env

RUNS = 7
GOAL_S = 0.15
QUIET_GOAL_S = 0.08


def _time(cmd, env, cwd) -> tuple[float, float]:
    """(wall time, CPU time: user + system) of one run of `cmd` [s]."""
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    took = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert r.returncode == 0, (cmd, r.stderr)
    return took, (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)


@pytest.mark.slow
def test_bench_startup(tmp_path):
    from rfv.capture import CaptureWriter

    cap = tmp_path / "small.mcap"
    with CaptureWriter(str(cap)) as w:
        data = stream_bytes(90)  # 2880 bytes: a small input (and within loop://'s 4 kB queue)
        for k in range(0, len(data), 320):
            w.write_raw(time.time_ns(), data[k:k + 320])
    env = rfv_env()
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env.pop("OPENBLAS_NUM_THREADS", None)  # the commands' own choice is measured
    env["PYTHONPYCACHEPREFIX"] = str(tmp_path / "pycache")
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
        "rfv --version": [sys.executable, "-c", RFV_MAIN, "--version"],
        "rfv --help": [sys.executable, "-c", RFV_MAIN, "--help"],
        "(import numpy)": [sys.executable, "-c", "import os; os.environ['OPENBLAS_NUM_THREADS'] = '1'; "
                           "import numpy"],
    }
    script = Path(sys.executable).parent / "rfv"  # the console script pip writes
    if script.is_file():
        commands["decode (rfv script)"] = [sys.executable, str(script), "decode", vector, "-o",
                                           str(tmp_path / "d.csv")]
    times = {k: [] for k in commands}
    cpu = {k: [] for k in commands}
    for run in range(RUNS + 1):  # round 0 fills the bytecode cache and is not counted
        for name, cmd in commands.items():  # interleaved: load changes hit every command alike
            for f in ("d.csv", "e.csv", "e.mat", "r.mcap"):
                (tmp_path / f).unlink(missing_ok=True)
            took, used = _time(cmd, env, REPO)
            if run:
                times[name].append(took)
                cpu[name].append(used)
    base = statistics.median(times["python3 -c pass"])
    base_cpu = statistics.median(cpu["python3 -c pass"])
    print(f"\nload average {os.getloadavg()}; median of {RUNS} runs, with a bytecode cache "
          "(wall time; in brackets the CPU time, less sensitive to a loaded machine)")
    print(f"{'python3 -c pass':20s} {base:.3f} s  (cpu {base_cpu:.3f} s)")
    for name in list(commands)[1:]:
        med = statistics.median(times[name])
        mc = statistics.median(cpu[name])
        over = med - base
        verdict = ("reference" if name.startswith("(") else
                   f"within {QUIET_GOAL_S} s" if over <= QUIET_GOAL_S else
                   f"within {GOAL_S} s" if over <= GOAL_S else f"over {GOAL_S} s")
        print(f"{name:20s} {med:.3f} s  baseline + {over:.3f} s  (cpu + {mc - base_cpu:.3f} s)  "
              f"{over / base + 1:4.2f} x  {verdict}")
