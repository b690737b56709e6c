"""rfv validate on captures of the simulated board (raw byte file and MCAP capture)."""

import math
import subprocess
import sys

import pytest

from rfv.sil import scenarios
from rfv.sil.board import SimBoard
from rfv.sil.sensors.vn100 import Vn100Noise
from rfv.validate.compare import compare

RFV = [sys.executable, "-c", "import sys; from rfv.cli import main; sys.exit(main(sys.argv[1:]))"]
ATT = Vn100Noise().attitude_noise[0]  # 0.05 deg, 1 sigma
GYRO = Vn100Noise().gyro_sigma()  # 1.22e-3 rad/s, 1 sigma


@pytest.fixture(scope="module")
def kick_capture(tmp_path_factory):
    b = SimBoard(scenarios.get("yaw-kick").board_config(seed=21))
    data = b.run(5.0)
    b.close()
    path = tmp_path_factory.mktemp("cap") / "kick.bin"
    path.write_bytes(data)
    return path


def test_matching_parameters_errors_are_at_sensor_noise_level(kick_capture):
    """Sensor level = 5 sigma of the VN-100's per-sample noise plus its timing: a sample is
    0.6 to 1.9 ms old at the tick (800 Hz against 500 Hz plus latency and transmission), so a
    signal carries up to one output interval (1.25 ms) of timing uncertainty, i.e. an error of
    1.25 ms x its rate of change."""
    import numpy as np

    c = compare(kick_capture, "set1")
    assert c.samples > 2480 and c.seq_gaps == 0
    T = 1.25e-3

    def rate_rms(name):
        return float(np.sqrt(np.mean(np.gradient(c.measured[name], c.t) ** 2)))

    for name, noise in (("alpha", ATT), ("sigma", ATT), ("alpha_dot", GYRO), ("sigma_dot", GYRO)):
        assert c.rms[name] < 5 * noise + T * rate_rms(name), (name, c.rms[name], 5 * noise, T * rate_rms(name))
    # yF_dot from differentiated wheel angles (one count = 1.5e-3 rad) and wheel angles
    assert c.rms["yF_dot"] < 0.005 and c.rms["theta1"] < 0.05 and c.rms["theta2"] < 0.05, c.rms


def test_wrong_parameters_errors_grow(kick_capture, tmp_path):
    good = compare(kick_capture, "set1").rms
    wrong_file = tmp_path / "wrong.toml"
    from rfv.model.params import load_params
    p = load_params("set1")
    fields = {k: getattr(p, k) for k in p.__dataclass_fields__}
    fields.update(mu_visc=2 * p.mu_visc, Ix=1.2 * p.Ix)
    wrong_file.write_text("".join(f"{k} = {v!r}\n" for k, v in fields.items()))
    for params in ("set2", str(wrong_file)):
        bad = compare(kick_capture, params).rms
        for name in ("alpha", "alpha_dot", "sigma_dot"):
            assert bad[name] > 10 * good[name], (params, name, bad[name], good[name])


def test_validate_cli_reads_mcap_and_writes_report(kick_capture, tmp_path):
    from rfv.capture import CaptureWriter

    data = kick_capture.read_bytes()
    cap = tmp_path / "kick.mcap"
    with CaptureWriter(str(cap), metadata={"port": "sim", "baud": "230400"}, fsync=False) as w:
        for i in range(0, len(data), 512):  # reads of 512 bytes, 16 ms of wall time apart
            w.write_raw(1_700_000_000_000_000_000 + i * 31_250, data[i:i + 512])
    out = tmp_path / "report"
    proc = subprocess.run([*RFV, "validate", str(cap), "--params", "set1", "-o", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == ["fig4_alpha.png", "fig5_sigma.png", "fig6_wheels.png", "rms_errors.csv", "rms_errors.md"]
    rows = (out / "rms_errors.csv").read_text().splitlines()
    assert rows[0] == "signal,unit,rms_error,measured_rms" and len(rows) == 8
    alpha = float(next(r for r in rows if r.startswith("alpha,")).split(",")[2])
    assert alpha == pytest.approx(compare(kick_capture, "set1").rms["alpha"], rel=1e-5)
    assert (out / "fig4_alpha.png").stat().st_size > 20000


def test_validate_bad_input_one_line(tmp_path):
    junk = tmp_path / "junk.bin"
    junk.write_bytes(b"\x00" * 1000)
    for args in ([str(junk), "-o", str(tmp_path / "r")], [str(tmp_path / "missing.bin"), "-o", str(tmp_path / "r")]):
        proc = subprocess.run([*RFV, "validate", *args], capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
