"""Session-scoped simulated-board captures and their identification, shared by the tests here."""

from __future__ import annotations

import pytest
from ident_cases import RECOVERY_SEEDS, YAW_KICK, make_capture, start_params


@pytest.fixture(scope="session")
def ident_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("identify")


@pytest.fixture(scope="session")
def yawkick_captures(ident_dir):
    """seed -> (capture path, start params path): 60 s of yaw-kick free decay, truth set1."""
    out = {}
    for seed in RECOVERY_SEEDS:
        cap = make_capture(ident_dir / f"yawkick_{seed}.bin", seed, 60.0, **YAW_KICK)
        start, text = start_params(seed)
        sp = ident_dir / f"start_{seed}.toml"
        sp.write_text(text)
        out[seed] = (cap, sp)
    return out


@pytest.fixture(scope="session")
def identified(yawkick_captures, ident_dir):
    """seed -> (estimates.toml as a dict, output dir) of `rfv identify CAPTURE --params START -o DIR`."""
    import tomllib

    from rfv.cli import main

    out = {}
    for seed, (cap, sp) in yawkick_captures.items():
        d = ident_dir / f"out_{seed}"
        assert main(["identify", str(cap), "--params", str(sp), "-o", str(d)]) == 0
        out[seed] = (tomllib.loads((d / "estimates.toml").read_text()), d)
    return out
