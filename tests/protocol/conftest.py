"""Fixtures of the protocol tests: the native C++ tools (built with g++ into build/protocol/)."""

from __future__ import annotations

from pathlib import Path

import pytest


from rfv_protocol_testkit import build_tool


@pytest.fixture(scope="session")
def make_vectors_tool() -> Path:
    return build_tool("make_vectors")


@pytest.fixture(scope="session")
def decode_frames_tool() -> Path:
    return build_tool("decode_frames")


@pytest.fixture(scope="session")
def encode_frames_tool() -> Path:
    return build_tool("encode_frames")


@pytest.fixture(scope="session")
def encode_batches_tool() -> Path:
    return build_tool("encode_batches")
