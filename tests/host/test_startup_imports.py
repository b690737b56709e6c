"""Quick start-up: what each everyday command imports (the time itself is printed by
benchmarks/bench_startup.py, never asserted). Nothing of Qt, matplotlib or sympy in any of
them, no scipy in decode/stats/export (CSV and .mat)/record/replay --to-port, and no scipy.integrate
(1-2 s to import) in the lockstep simulated board. Each command also leaves out what it does
not use: construct (the per-frame encoder's layouts), numpy.ma (np.unique and np.median
import it), tqdm (shown only for big exports), the MCAP writer (importlib.metadata) where
nothing is written, the MCAP reader where nothing is read, the official MCAP record classes
where only reading (rfv.capture.mcap_records parses them), pyserial where no port is opened,
and numpy where no array is made: record before the first telemetry arrives (the table rows
of its JSON channels), replay --to-port (it only walks the received messages). Those that
import numpy run it with one OpenBLAS thread (no thread pool: the process has one thread).
`rfv --version` imports no command module; `rfv --help` imports every command module but none
of what their options need (scenarios, radio profiles, fit defaults, numpy), and prints the
same help as the parser with every command registered in full.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import time

import pytest

from hostframes import stream_bytes
from hostsupport import REPO, rfv_env
from rfv.capture import CaptureWriter

BASE_ONLY = str(REPO / "tests" / "support" / "rfv_base_only.py")
NEVER = {"PySide6", "shiboken6", "pyqtgraph", "matplotlib", "sympy", "scipy.integrate", "foxglove"}
#: needed by none of decode, stats, export to CSV, record and replay --to-port
NOT_USED = {"construct", "numpy.ma", "tqdm", "rfv.sil.board", "rfv.firmware.core"}
_WRITER = {"mcap.writer", "importlib.metadata", "rfv.capture.writer"}
_READER = {"rfv.capture.reader"}
_PORT = {"serial", "rfv.transport.port", "rfv.transport.reconnect"}
_ARRAYS = {"numpy", "rfv.protocol.table", "rfv.capture.stream_table"}
_RECORDS = {"mcap.records", "mcap.data_stream"}  # the reader parses its records itself
NOT_USED_BY = {"decode": {"mcap"} | _WRITER | _PORT, "stats": _WRITER | _PORT | _RECORDS,
               "export": _WRITER | _PORT | _RECORDS, "export .mat": _WRITER | _PORT | _RECORDS,
               "record": _READER | _ARRAYS, "replay": _WRITER | _ARRAYS | _RECORDS}
#: what each command does use (so a renamed module cannot make the checks above vacuous)
USED_BY = {"decode": {"rfv.protocol.bulk", "numpy"},
           "stats": {"rfv.capture.reader", "rfv.protocol.bulk", "numpy"},
           "export": {"rfv.capture.reader", "rfv.protocol.csv_fast", "numpy"},
           "export .mat": {"rfv.capture.reader", "rfv.protocol.mat5", "numpy"},
           "record": {"rfv.capture.writer", "mcap.writer", "serial", "rfv.protocol.stream",
                      "rfv.protocol.batch"},
           "replay": {"rfv.capture.reader", "rfv.capture.replay", "serial"}}
#: what the option lists of the commands import (not needed for the top-level help)
OPTION_IMPORTS = {"numpy", "rfv.sil.scenarios", "rfv.sil.air", "rfv.sil.board", "rfv.identify.fit",
                  "rfv.firmware.emulate", "rfv.firmware.tickfile", "scipy"}


def run_reported(args, cwd) -> tuple[set[str], int | None, str]:
    """(modules imported, threads at exit or None, stdout) of `rfv ARGS` (RFV_BLOCK=0)."""
    env = rfv_env()
    env["RFV_BLOCK"] = "0"
    env.pop("OPENBLAS_NUM_THREADS", None)
    r = subprocess.run([sys.executable, BASE_ONLY, *args], capture_output=True, text=True, env=env,
                       cwd=cwd, timeout=300)
    assert r.returncode == 0, r.stderr
    line = [ln for ln in r.stderr.splitlines() if ln.startswith("modules: ")][-1]
    threads = [int(ln.split()[1]) for ln in r.stderr.splitlines() if ln.startswith("threads: ")]
    return set(line[len("modules: "):].split(",")), (threads[-1] if threads else None), r.stdout


def imported(args, cwd) -> set[str]:
    return run_reported(args, cwd)[0]


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    path = tmp_path_factory.mktemp("start") / "small.mcap"
    with CaptureWriter(str(path)) as w:
        data = stream_bytes(90)  # 2880 bytes: a small input (and within loop://'s 4 kB queue)
        for k in range(0, len(data), 320):
            w.write_raw(time.time_ns(), data[k:k + 320])
    return path


def test_everyday_commands_import_nothing_heavy(capture, tmp_path):
    vector = str(REPO / "protocol" / "vectors" / "angle_wrap.bin")
    runs = {
        "decode": ["decode", vector, "-o", str(tmp_path / "d.csv")],
        "stats": ["stats", str(capture)],
        "export": ["export", str(capture), "-o", str(tmp_path / "e.csv")],
        "export .mat": ["export", str(capture), "-o", str(tmp_path / "e.mat")],
        "record": ["record", "--port", "loop://", "-o", str(tmp_path / "r.mcap"), "--duration", "0.05"],
        "replay": ["replay", str(capture), "--to-port", "loop://", "--speed", "0"],
    }
    for name, args in runs.items():
        mods, threads, _ = run_reported(args, tmp_path)
        assert "rfv.cli" in mods  # the report sees the imports
        if threads is not None and (os.cpu_count() or 1) > 1:
            assert threads == 1, (name, threads)  # no OpenBLAS pool (it starts one per core)
        assert not (mods & NEVER), (name, mods & NEVER)
        assert "scipy" not in mods, name
        assert not (mods & NOT_USED), (name, mods & NOT_USED)
        assert not (mods & NOT_USED_BY[name]), (name, mods & NOT_USED_BY[name])
        assert USED_BY[name] <= mods, (name, USED_BY[name] - mods)  # the list above is not stale


def test_lockstep_simulated_board_does_not_import_the_ode_solvers(tmp_path):
    mods = imported(["sil", "--lockstep", "--duration", "0.1", "--out", str(tmp_path / "s.bin")], tmp_path)
    assert "rfv.firmware.core" in mods and "rfv.sil.board" in mods
    assert not (mods & NEVER), mods & NEVER


def test_version_imports_no_command(tmp_path):
    mods, _, out = run_reported(["--version"], tmp_path)
    from rfv import __version__

    assert out == f"rfv {__version__}\n"
    commands = {m for m in mods if m.startswith("rfv.cli.")}
    assert commands == set(), commands


def test_top_level_help_imports_no_option_lists(tmp_path, monkeypatch):
    from rfv.cli import build_parser, command_names

    monkeypatch.setenv("COLUMNS", "100")  # argparse's line width, the same in both runs
    mods, _, out = run_reported(["--help"], tmp_path)
    names = command_names()
    assert {"decode", "record", "sil", "firmware", "identify"} <= set(names)
    assert {f"rfv.cli.{n}" for n in names} <= mods  # every command was asked for its help line
    assert not (mods & OPTION_IMPORTS), mods & OPTION_IMPORTS
    assert not (mods & NEVER), mods & NEVER
    full = io.StringIO()
    with contextlib.redirect_stdout(full):
        build_parser([]).print_help()  # every command registered in full
    assert out == full.getvalue()
    for n in names:
        assert f"\n    {n} " in out or f"\n    {n}\n" in out, n
