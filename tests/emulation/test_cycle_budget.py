"""The core's worst 2 ms cycle on the emulated Cortex-M7 stays within 5% of the STM32F767's
432,000 cycles per period (216 MHz x 2 ms).

Deterministic, not a timing: QEMU's -icount makes the instruction count of every cycle a pure
function of the image and the tick file (test_emulator.test_measurement_is_deterministic).
Instructions stand in for cycles here; docs/emulation.md discusses by how much the M7's real
cycle count may differ (dual issue, flash wait states, caches). A cycle is every core call of one
period: the feeds of received bytes, the polls that parse them, the tick, the takes.
benchmarks/bench_cycle_cost.py prints the full distribution.
"""

from __future__ import annotations

import numpy as np
import pytest

from rfv.firmware import emulate as em

import tickgen
from sim_cases import SIM_CASES

BUDGET_FRACTION = 0.05
BUDGET = int(BUDGET_FRACTION * em.STM32_CYCLES_PER_PERIOD)  # 21,600


def _report(name: str, r: em.EmulationResult) -> str:
    k = int(np.argmax(r.cycle_instructions))
    parts = ", ".join(f"{c} {int(r.per_class[c][k])}" for c in em.CALL_CLASSES if r.per_class[c][k])
    return (f"{name}: worst cycle {int(r.cycle_instructions[k])} instructions "
            f"({100 * r.cycle_instructions[k] / em.STM32_CYCLES_PER_PERIOD:.2f}% of 432,000) at tick {k}: {parts}; "
            f"median {int(np.median(r.cycle_instructions))}")


@pytest.mark.parametrize("name", list(tickgen.SCENARIOS))
def test_worst_cycle_of_generated_scenario_within_budget(name, recorded, arm_image):
    path, _ = recorded(name)
    r = em.emulate(path, image=arm_image)
    worst = int(r.cycle_instructions.max())
    assert worst <= BUDGET, _report(name, r)


@pytest.mark.parametrize("case", list(SIM_CASES))
def test_worst_cycle_of_simulated_board_scenario_within_budget(case, sim_recorded, arm_image):
    r = em.emulate(sim_recorded(case), image=arm_image)
    worst = int(r.cycle_instructions.max())
    assert worst <= BUDGET, _report(case, r)
