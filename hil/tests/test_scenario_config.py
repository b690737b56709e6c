"""A scenario becomes a BoardConfig in one place, Scenario.board_config, and every caller uses it.

* No module of the package, the tests or the benchmarks builds a BoardConfig(...) from a
  scenario by hand (a call in a function that looks a scenario up, or whose arguments take a
  scenario's initial state, inputs or parameters), so the command line (rfv sil, rfv firmware
  emulate), the tick-file cases of the emulation tests, the HIL tests and the benchmarks cannot
  differ in how a scenario is set up (body inputs, firmware overrides, scenario name). A
  BoardConfig of a state that is not a scenario's is built directly.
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
from rfv.sil.air import DEFAULT_RADIO

REPO = Path(__file__).resolve().parents[2]
T = np.linspace(0.0, 1.5, 301)


SCENARIO_ATTRS = {"s0", "inputs_for", "params_for", "SCENARIOS"}  # sc.s0(), scenarios.params_for, ...
SCENARIO_NAMES = {"params_for", "SCENARIOS", "Scenario"}


def _called(node: ast.AST, name: str) -> bool:
    f = node.func if isinstance(node, ast.Call) else None
    return (isinstance(f, ast.Name) and f.id == name) or (isinstance(f, ast.Attribute) and f.attr == name)


def _uses_a_scenario(tree: ast.AST) -> bool:
    for n in ast.walk(tree):
        if isinstance(n, ast.Attribute) and (n.attr in SCENARIO_ATTRS or
                                             (n.attr == "get" and isinstance(n.value, ast.Name)
                                              and n.value.id == "scenarios")):
            return True
        if isinstance(n, ast.Name) and n.id in SCENARIO_NAMES:
            return True
    return False


def _scenario_board_configs(tree: ast.AST) -> list[int]:
    """Lines of BoardConfig(...) calls made from a scenario: in a function that uses one, or
    taking one's state, inputs or parameters in the call itself."""
    scopes = [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))]
    lines = set()
    for scope in [tree, *scopes]:
        calls = [n for n in ast.walk(scope) if _called(n, "BoardConfig")]
        whole = scope is not tree and _uses_a_scenario(scope)
        lines |= {c.lineno for c in calls if whole or _uses_a_scenario(c)}
    return sorted(lines)


def test_no_board_config_is_built_from_a_scenario_by_hand():
    files = [p for top in ("host", "tests", "hil", "benchmarks") for p in (REPO / top).rglob("*.py")]
    assert len(files) > 50
    found = {p.relative_to(REPO).as_posix(): _scenario_board_configs(ast.parse(p.read_text())) for p in files}
    # the one place that does it is found, so the check sees the pattern ...
    assert found.pop("host/rfv/sil/scenarios.py")
    # ... and nothing else does it
    by_hand = {f: lines for f, lines in found.items() if lines}
    assert not by_hand, by_hand
    hand = ("def f(name):\n    sc = scenarios.get(name)\n    p = scenarios.params_for(sc, None)\n"
            "    return BoardConfig(params=p, s0=sc.s0(), seed=1)\n")
    direct = "def g(p, s0):\n    return BoardConfig(params=p, s0=s0, seed=1)\n"
    assert _scenario_board_configs(ast.parse(hand)) == [4] and _scenario_board_configs(ast.parse(direct)) == []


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
    # rfv sil's defaults: the radio the firmware's default configuration targets, in API mode
    ref = sc.board_config("set2", initial={"alpha0": 0.05}, seed=3, radio=DEFAULT_RADIO, xbee="api")
    assert duration == sc.duration
    for f in ("params", "s0", "firmware", "seed", "scenario", "meta", "xbee", "radio", "substeps", "block"):
        assert getattr(cfg, f) == getattr(ref, f), f
    np.testing.assert_array_equal(_samples(cfg.body_inputs), _samples(ref.body_inputs))


@pytest.mark.parametrize("name", ["lift-off", "yaw-kick"])
def test_scenario_inputs_reach_the_physics_child_process(name):
    # lift-off has body inputs: the child process integrates the same thrust ramp (the inputs
    # pickle), so bytes, truth and the lift-off/touch-down events equal the in-process run's;
    # yaw-kick rolls with no inputs: the child's compiled blocks give the in-process rows
    from rfv.sil.board import SimBoard

    out = []
    for parallel in (False, True):
        b = SimBoard(scenarios.get(name).board_config(seed=2, parallel_physics=parallel))
        try:
            data = b.run(0.8) + b.run(4.5)  # past the first blocks the child integrated ahead
            out.append((data, b.truth(), [(e.kind, e.t) for e in b.plant.events]))
        finally:
            b.close()
    (d0, t0, e0), (d1, t1, e1) = out
    assert [k for k, _ in e0] == (["lift-off", "touch-down"] if name == "lift-off" else [])
    assert d1 == d0 and e1 == e0
    np.testing.assert_array_equal(t1, t0)


def test_inputs_that_do_not_pickle_are_refused_for_the_child_process():
    from rfv.sil.board import SimBoard

    sc = scenarios.get("yaw-kick")
    cfg = dataclasses.replace(sc.board_config(parallel_physics=True), body_inputs=lambda t: (0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="pickle"):
        SimBoard(cfg)


def test_unknown_initial_condition_is_refused():
    """A misspelt initial condition (``sigma`` for ``sigma0``) is an error naming it and the known
    keys, not silently the scenario's own value."""
    from rfv.errors import RfvError

    sc = scenarios.get("yaw-kick")
    assert sc.s0(sigma0=0.25, v0=None)[2] == 0.25
    with pytest.raises(RfvError, match=r"unknown initial condition sigma \(one of sigma0, sigma_dot0"):
        sc.board_config(initial={"sigma": 0.25})
