"""Fixtures of the host-suite tests (helpers are in tests/support: hostsupport.py, hostframes.py)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from hostsupport import OUTPUT, Pty


@pytest.fixture
def pty_pair():
    p = Pty()
    yield p
    p.close()


@pytest.fixture
def output_dir() -> Path:
    OUTPUT.mkdir(parents=True, exist_ok=True)
    return OUTPUT
