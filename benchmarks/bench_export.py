"""Time to export a one-hour capture (1.8 million telemetry samples) to .csv, .npz and .mat.

Run: python3 -m pytest benchmarks/bench_export.py -m slow -s
Target: at most 10 s per format. Printed against two baselines measured in the same
run: reading the capture file's bytes (the I/O floor) and numpy.save of the decoded table
(the fastest possible write of the same numbers).

The capture: one 32.768 s block of 16384 frames (a whole number of seq and t_board wraps, so
the repeats join seamlessly on the wire) is decoded and encoded through the real recording
path (StreamDecoder, SampleEncoder, 320-byte reads every 20 ms); the hour is 110 repeats of
that block's raw and JSON messages with shifted timestamps, written with CaptureWriter.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]

from hostframes import stream_bytes
from hostsupport import RFV_MAIN, rfv_env

BLOCK = 16384  # frames: 16384 x 20 ticks = 5 x 65536 (t_board), 64 x 256 (seq)
REPEATS = 110  # 110 x 16384 = 1 802 240 samples = 3604.5 s
READ = 320  # bytes per simulated port read (10 frames, 20 ms)


def make_hour_capture(path: Path) -> int:
    from rfv.capture import CaptureWriter, topics
    from rfv.capture.samples import SampleEncoder
    from rfv.protocol.stream import StreamDecoder

    data = stream_bytes(BLOCK)
    dec, enc = StreamDecoder(), SampleEncoder()
    reads = []  # (offset_ns, raw bytes, [(json, publish offset ns)])
    for k in range(0, len(data), READ):
        t = (k // READ) * 20_000_000
        frames = dec.feed(data[k:k + READ])
        reads.append((t, data[k:k + READ], [(j, p) for _, j, p in enc.encode(frames, t)]))
    tail = dec.finish()
    assert not tail
    w = CaptureWriter(str(path), metadata={"port": "bench", "baud": 230400},
                      flush_interval=1.0)
    t0 = 1_700_000_000_000_000_000
    block_ns = BLOCK * 2_000_000
    for r in range(REPEATS):
        base = t0 + r * block_ns
        for t, raw, samples in reads:
            w.write_message(topics.RAW, base + t, raw)
            for j, p in samples:
                w.write_message(topics.TELEMETRY, base + t, j, base + p)
    w.close()
    return BLOCK * REPEATS


@pytest.mark.slow
def test_export_one_hour(tmp_path):
    path = tmp_path / "hour.mcap"
    t = time.perf_counter()
    n = make_hour_capture(path)
    print(f"\nbuilt {path.name}: {n} samples, {path.stat().st_size / 1e6:.1f} MB in "
          f"{time.perf_counter() - t:.1f} s")

    t = time.perf_counter()
    path.read_bytes()
    read_floor = time.perf_counter() - t
    from rfv.capture import read_capture
    from rfv.capture.analysis import decode_capture, table_with_host_time
    t = time.perf_counter()
    cap = read_capture(path)
    t_read = time.perf_counter() - t
    t = time.perf_counter()
    table = table_with_host_time(cap, decode_capture(cap))
    t_decode = time.perf_counter() - t
    assert len(table) == n
    t = time.perf_counter()
    np.save(tmp_path / "floor.npy", table)
    save_floor = time.perf_counter() - t
    print(f"baselines: file read {read_floor:.2f} s, numpy.save of the table {save_floor:.2f} s; "
          f"rfv read_capture {t_read:.2f} s, decode {t_decode:.2f} s")

    for ext in (".csv", ".npz", ".mat"):
        out = tmp_path / f"hour{ext}"
        t = time.perf_counter()
        r = subprocess.run([sys.executable, "-c", RFV_MAIN, "export", str(path), "-o", str(out)],
                           capture_output=True, text=True, env=rfv_env(), cwd=REPO)
        dt = time.perf_counter() - t
        assert r.returncode == 0, r.stderr
        assert r.stdout.startswith(f"wrote {n} samples")
        print(f"rfv export {ext}: {dt:6.2f} s  {n / dt / 1e6:5.2f} M samples/s  "
              f"{dt / 10:.2f} x the 10 s target  {dt / save_floor:5.1f} x numpy.save  "
              f"({out.stat().st_size / 1e6:.0f} MB)")
