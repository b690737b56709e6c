"""`rfv demo` without a display: 10 s of the real-time board recorded through the live window,
then the capture, the validation report and the screenshot (takes ~15 s)."""

import os
import re
import subprocess
import sys
from pathlib import Path

RFV = [sys.executable, "-c", "import sys; from rfv.cli import main; sys.exit(main(sys.argv[1:]))"]


def test_demo_headless_writes_capture_report_and_screenshot(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    proc = subprocess.run([*RFV, "demo"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout

    def path_of(label):
        m = re.search(rf"^rfv demo: {label}\s+(\S+)", out, re.M)
        assert m, out
        return Path(m.group(1))

    capture, report, shot = path_of("capture"), path_of("validation report"), path_of("screenshot")
    assert capture.parent.parent == tmp_path  # in ./rfv-demo-<time>/
    assert capture.stat().st_size > 100_000  # ~10 s of 500 Hz telemetry, raw and decoded
    assert shot.stat().st_size > 50_000 and shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert {"fig4_alpha.png", "fig5_sigma.png", "fig6_wheels.png", "rms_errors.csv", "rms_errors.md"} <= \
        {p.name for p in report.iterdir()}
    m = re.search(r"(\d+) frames received, (\d+) CRC failures, (\d+) frames lost", out)
    assert m and int(m.group(1)) > 0 and int(m.group(2)) == 0  # frames: batches of ~7-12 samples
    # The board's whole stream over the time it ran (TelemetryBatch frames on its default radio,
    # 802.15.4): every sample index from the first to the last, stepped by the board's decimation.
    # 10 s of a real-time board give ~4,950 samples quietly; a loaded machine's board runs behind
    # the wall clock, so what is asserted is completeness over at least 2 s of board time.
    import numpy as np
    from rfv.capture import read_capture
    from rfv.capture.analysis import decode_capture
    res = decode_capture(read_capture(str(capture)))
    tel = res.telemetry
    assert res.samples_lost == 0 and len(tel) > 1000 and tel["t_board"][-1] - tel["t_board"][0] > 2.0
    assert np.array_equal(np.diff(tel["index"]), tel["decimation"][1:]), "samples missing from the capture"
    alpha_rms = float(re.search(r"alpha ([0-9.e-]+)", out.split("RMS error")[1]).group(1))
    assert alpha_rms < 0.01  # the model and the board's capture agree
