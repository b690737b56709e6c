"""Simulated-board captures for the identification tests and benchmarks: the real firmware
stream of rfv.sil (sensor noise on) written to raw byte files, as `rfv sil --out` does, and
start parameter sets 30-50 % off set1."""

from __future__ import annotations

import numpy as np

from rfv.errors import RfvError
from rfv.identify.fit import DEFAULT_FIT
from rfv.model.params import KEYS, load_params
from rfv.sil import scenarios
from rfv.sil.board import SimBoard

RECOVERY_SEEDS = (11, 12)
YAW_KICK = dict(sigma_dot0=5.0, alpha0=0.5, alpha_dot0=2.0)  # the yaw-kick scenario's state


def make_capture(path, seed: int, duration: float, sigma_dot0: float, alpha0: float, alpha_dot0: float,
                 params=None, **cfg):
    """The yaw-kick scenario (free decay, set1 unless params) from the given initial state."""
    initial = dict(sigma0=0.0, v0=0.0, sigma_dot0=sigma_dot0, alpha0=alpha0, alpha_dot0=alpha_dot0)
    b = SimBoard(scenarios.get("yaw-kick").board_config(params, initial=initial, seed=seed, **cfg))
    b.keep_truth = False
    try:
        data = b.run(duration) + b.flush_radio()
    finally:
        b.close()
    path.write_bytes(data)
    return path


def start_params(seed: int):
    """set1 with every default-fitted parameter 30-50 % off (random directions, redrawn until the set
    passes the physical checks), and as a TOML text."""
    truth = load_params("set1")
    rng = np.random.default_rng(seed)
    while True:  # a start set a file may hold (the physical checks of rfv.model.params)
        changes = {k: float(getattr(truth, k) * (1.0 + rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 0.5)))
                   for k in DEFAULT_FIT}
        start = truth.replace(**changes)
        try:
            start.check_physical()
            break
        except RfvError:
            continue
    return start, "".join(f"{k} = {getattr(start, k)!r}\n" for k in KEYS)
