"""Fixtures of the emulation tests: the ARM image, recorded scenarios, the tick generator."""

from __future__ import annotations

from pathlib import Path

import pytest
import sim_cases
import tickgen


@pytest.fixture(scope="session")
def arm_image() -> Path:
    """build/arm/rfv_mps2_an500.elf, built on demand (CMake, ARM toolchain file)."""
    from rfv.firmware import emulate

    return emulate.ensure_image()


@pytest.fixture(scope="session")
def tick_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("ticks")


@pytest.fixture(scope="session")
def recorded(tick_dir):
    """name -> (path of the tick file, the tickgen.Recording), recorded once per session."""
    cache = {}

    def get(name: str):
        if name not in cache:
            rec = tickgen.record(tickgen.SCENARIOS[name])
            cache[name] = (rec.writer.save(tick_dir / f"{name}.ticks"), rec)
        return cache[name]

    return get


@pytest.fixture(scope="session")
def sim_recorded(tick_dir):
    cache = {}

    def get(case: str) -> Path:
        if case not in cache:
            cache[case] = sim_cases.record_sim(case, tick_dir / f"sim-{case}.ticks")
        return cache[case]

    return get
