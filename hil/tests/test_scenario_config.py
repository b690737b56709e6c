"""A scenario becomes a BoardConfig in one place, Scenario.board_config, and every caller uses it.

* No module of the package, the tests or the benchmarks calls BoardConfig(...) except
  rfv/sil/scenarios.py, so the command line (rfv sil, rfv firmware emulate), the tick-file cases
  of the emulation tests, the HIL tests and the benchmarks cannot differ in how a scenario is set
  up (body inputs, firmware overrides, scenario name).
* What board_config sets: the inputs computed for the parameters actually used, the scenario's
  firmware overrides under the caller's, the initial-condition overrides, the name the physics
  child process rebuilds the inputs from.
"""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rfv.cli import build_parser
from rfv.cli.sil import board_config_from_args
from rfv.sil import scenarios

REPO = Path(__file__).resolve().parents[2]
T = np.linspace(0.0, 1.5, 301)


def _calls_to(name: str, path: Path) -> list[int]:
    tree = ast.parse(path.read_text(), filename=str(path))
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            if (isinstance(f, ast.Name) and f.id == name) or (isinstance(f, ast.Attribute) and f.attr == name):
                lines.append(node.lineno)
    return lines


def test_only_scenarios_builds_a_board_config():
    files = [p for top in ("host", "tests", "hil", "benchmarks") for p in (REPO / top).rglob("*.py")]
    assert len(files) > 50
    found = {p.relative_to(REPO).as_posix(): _calls_to("BoardConfig", p) for p in files}
    callers = {f: lines for f, lines in found.items() if lines}
    assert callers == {"host/rfv/sil/scenarios.py": callers.get("host/rfv/sil/scenarios.py")}, callers
    assert callers["host/rfv/sil/scenarios.py"]


def _samples(inputs):
    return np.array([inputs(t) for t in T]) if inputs is not None else None


@pytest.mark.parametrize("name", sorted(scenarios.SCENARIOS))
def test_board_config_carries_the_whole_scenario(name):
    sc = scenarios.get(name)
    cfg = sc.board_config(seed=5)
    p = scenarios.params_for(sc, None)
    assert cfg.params == p and cfg.s0 == sc.s0() and cfg.seed == 5
    assert cfg.scenario == name and cfg.meta == {"scenario": name, "params": sc.params}
    assert cfg.firmware == sc.firmware
    want = _samples(sc.inputs_for(p))
    got = _samples(cfg.body_inputs)
    assert (want is None) == (got is None) == (sc.body_inputs is None)
    if want is not None:
        np.testing.assert_array_equal(got, want)


def test_inputs_follow_the_parameters_used():
    sc = scenarios.get("lift-off")
    heavy = scenarios.params_for(sc, None).replace(mB=2.4)
    cfg = sc.board_config(heavy)
    assert cfg.params is heavy and cfg.meta["params"] == "custom"
    thrust = _samples(cfg.body_inputs)[:, 0]
    weight = (heavy.mB + 2 * heavy.mW) * heavy.g
    assert thrust.max() == pytest.approx(1.25 * weight)  # the ramp's peak is 1.25 x this weight


def test_firmware_overrides_merge_and_initial_conditions_override():
    sc = dataclasses.replace(scenarios.get("yaw-kick"), firmware={"enc_cpr": 512, "contact_debounce": 3})
    cfg = sc.board_config("set2", initial={"alpha0": 0.2, "v0": None}, firmware={"contact_debounce": 5})
    assert cfg.firmware == {"enc_cpr": 512, "contact_debounce": 5}
    assert cfg.params == scenarios.params_for(sc, "set2") and cfg.meta["params"] == "set2"
    assert cfg.s0 == sc.s0(alpha0=0.2) and cfg.s0[3] == 0.2 and cfg.s0[7] == sc.sigma_dot0
    with pytest.raises(TypeError, match="body_inputs"):
        sc.board_config(body_inputs=None)


def test_rfv_sil_command_line_gives_the_same_config():
    args = build_parser().parse_args(["sil", "--scenario", "lift-off", "--seed", "3", "--lockstep",
                                      "--alpha0", "0.05", "--params", "set2"])
    cfg, duration = board_config_from_args(args)
    sc = scenarios.get("lift-off")
    ref = sc.board_config("set2", initial={"alpha0": 0.05}, seed=3)
    assert duration == sc.duration
    for f in ("params", "s0", "firmware", "seed", "scenario", "meta", "xbee", "substeps", "block"):
        assert getattr(cfg, f) == getattr(ref, f), f
    np.testing.assert_array_equal(_samples(cfg.body_inputs), _samples(ref.body_inputs))
