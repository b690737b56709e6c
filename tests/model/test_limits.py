"""Extreme but well-formed parameters, initial conditions and step counts: one line and exit 2
(no traceback, no hang, no TiB allocation); a diverging integration stops with one line; thrust
that lifts the wheels is said."""

from __future__ import annotations

import math

import pytest

from rfv.cli import main as rfv_main
from rfv.errors import RfvError
from rfv.model.dynamics import Inputs
from rfv.model.params import KEYS, RANGES, load_params, params_from_dict
from rfv.model.simulate import initial_state, simulate

SET1 = {k: getattr(load_params("set1"), k) for k in KEYS}


def run(capsys, *args):
    capsys.readouterr()
    code = rfv_main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def params_file(tmp_path, **changes):
    values = dict(SET1, **changes)
    path = tmp_path / "p.toml"
    path.write_text("".join(f"{k} = {v!r}\n" if math.isfinite(v) else f"{k} = {v}\n"
                            for k, v in values.items()))
    return str(path)


BAD_PARAMS = [
    (dict(R=1e-300), "parameter R = 1e-300 m is outside the range of this model (0.001 to 10 m)"),
    (dict(g=1e300), "parameter g = 1e+300 m/s^2 is outside the range"),
    (dict(mB=1e6), "parameter mB = 1000000.0 kg is outside the range"),
    (dict(R=float("nan")), "parameter R must be finite"),
    (dict(mW=-0.08), "parameter mW must be > 0"),
    (dict(Iz=0.05), "triangle inequality Ix + Iy >= Iz"),
    (dict(Ix=0.05, Iy=0.05, Iz=0.05, h=-0.13), "|h| = 0.13 m must be less than the wheel radius"),
    (dict(Iyw=0.0004), "wheel moments break Ixw <= 2 Iyw"),
    (dict(Ixw=0.0015, Iyw=0.001), "exceeds mW R^2"),
]


@pytest.mark.parametrize("changes,message", BAD_PARAMS, ids=[next(iter(c)) + str(i) for i, (c, _) in enumerate(BAD_PARAMS)])
def test_parameter_sets_are_checked_for_physical_sense(tmp_path, capsys, changes, message):
    path = params_file(tmp_path, **changes)
    with pytest.raises(RfvError) as err:
        load_params(path)
    assert message in str(err.value)
    # every --params path refuses it with that one line
    for cmd in (["sim", "--params", path, "--duration", "0.1"],
                ["sil", "--params", path, "--duration", "0.1", "--out", str(tmp_path / "x.bin")],
                ["validate", str(tmp_path / "none.bin"), "--params", path, "-o", str(tmp_path / "r")]):
        code, _, stderr = run(capsys, *cmd)
        assert code == 2 and stderr.count("\n") == 1 and message in stderr, (cmd, stderr)
    assert not (tmp_path / "x.bin").exists() and not (tmp_path / "r").exists()


def test_builtin_sets_pass_and_ranges_hold_them():
    for name in ("set1", "set2"):
        p = load_params(name)
        for k, (lo, hi, _) in RANGES.items():
            assert lo <= getattr(p, k) <= hi
    assert params_from_dict(dict(SET1, Ixw=2 * SET1["Iyw"]))  # a flat disc: equality allowed


@pytest.mark.parametrize("args,message", [
    (["sim", "--sigma-dot0", "1e6"], "initial state: sigma_dot = 1e+06 rad/s is beyond the model's range"),
    (["sim", "--v0", "1e10"], "initial state: yF_dot = 1e+10 m/s is beyond the model's range"),
    (["sil", "--sigma-dot0", "1e6"], "initial state: sigma_dot = 1e+06 rad/s is beyond the model's range"),
    (["sil", "--v0", "1e10"], "initial state: yF_dot = 1e+10 m/s is beyond the model's range"),
    (["sim", "--duration", "1e9"], "is 5e+11 samples, more than 5e+06"),
    (["sim", "--dt", "1e-12"], "is 2e+13 samples, more than 5e+06"),
    (["sim", "--method", "rk4", "--dt", "1e-7", "--duration", "10"], "is 1e+08 samples, more than 5e+06"),
    (["sil", "--seed", "-1"], "--seed must be 0..4294967295, got -1"),
    (["sil", "--duration", "0.001"], "shorter than one 2 ms period: nothing would be simulated"),
    (["sil", "--duration", "1e9"], "--duration must be at most 86400 s"),
])
def test_initial_conditions_and_step_counts_are_bounded(tmp_path, capsys, args, message):
    if args[0] == "sil":
        args = args + ["--out", str(tmp_path / "x.bin")]
    code, _, stderr = run(capsys, *args)
    assert code == 2 and stderr.count("\n") == 1 and message in stderr, stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("method", ["rk45", "rk4"])
def test_diverging_integration_stops_with_one_line(tmp_path, capsys, method):
    inputs = tmp_path / "spin.csv"
    inputs.write_text("t,MxF\n0,50\n10,50\n")  # 50 N m about the axle, held: alpha_dot runs away
    out = tmp_path / "o.csv"
    code, _, stderr = run(capsys, "sim", "--inputs", str(inputs), "--duration", "10",
                          "--method", method, "--out", str(out))
    assert code == 2 and stderr.count("\n") == 1, stderr
    assert "the integration diverged at t = " in stderr and "alpha_dot = " in stderr
    t = float(stderr.split("at t = ")[1].split(" s")[0])
    assert 0.1 < t <= 1.0  # at the 500-step check of rk4, within 1 s
    assert not out.exists()


def test_thrust_above_the_weight_is_said(tmp_path, capsys):
    p = load_params("set1")
    weight = (p.mB + 2 * p.mW) * p.g
    inputs = tmp_path / "lift.csv"
    inputs.write_text(f"t,FzB\n0,0\n0.5,0\n0.6,{3 * weight!r}\n1,{3 * weight!r}\n")
    code, _, stderr = run(capsys, "sim", "--inputs", str(inputs), "--duration", "1",
                          "--out", str(tmp_path / "o.csv"))
    assert code == 0
    assert "warning: the wheels leave the ground at t = 0.534 s" in stderr, stderr
    assert f"against a weight of {weight:.4g} N" in stderr
    # no warning while the thrust stays below the weight
    res = simulate(p, initial_state(sigma_dot0=1.0), 1.0, inputs=Inputs(FzB=0.9 * weight))
    assert res.warnings == []
