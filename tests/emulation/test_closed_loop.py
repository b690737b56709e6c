"""The closed loop on the emulated Cortex-M7: a tick file of the simulated board driving its
rotors (boot, arm, 2 s of rolling and turning, DISARM and the ramp) replayed into the host build
and the ARM image gives the same bytes (ControlStatus with the ESC pulses included), the
controller with the allocation costs at most 10 % of the STM32F767's 432,000 cycles per 2 ms,
and the whole armed cycle stays within the firmware's 5 %."""

import numpy as np
import pytest

from rfv.firmware import emulate as em
from rfv.firmware import tickfile as tf
from rfv.protocol.bulk import decode_bytes
from rfv.protocol.stream import decode_all

from closedloop import record_closed_loop

CONTROL_BUDGET = int(0.10 * em.STM32_CYCLES_PER_PERIOD)  # 43,200
CORE_BUDGET = int(0.05 * em.STM32_CYCLES_PER_PERIOD)  # the rest of the core (tests/emulation/test_cycle_budget.py)
CORE_MARGIN = int(0.045 * em.STM32_CYCLES_PER_PERIOD)  # 19,440: the budget with a margin


#: The links the closed loop runs on: the simulated board's default (transparent XBee, one
#: Telemetry frame per period), and the firmware's default, XBee API mode with TelemetryBatch
#: frames sized for 802.15.4 (0x8B transmit statuses, CTS).
LINKS = {"transparent": {}, "api-802.15.4": dict(xbee="api", radio="802.15.4", laptop_api=False)}


@pytest.fixture(scope="module", params=list(LINKS))
def closed_loop_ticks(tick_dir, request):
    return record_closed_loop(tick_dir / f"closed-loop-{request.param}.ticks", **LINKS[request.param])


def test_closed_loop_host_and_arm_identical(closed_loop_ticks, arm_image):
    path, k_arm, n = closed_loop_ticks
    host = tf.replay_host(path, states=True)
    arm = em.emulate(path, image=arm_image, states=True)
    assert arm.ticks == host.ticks == n
    assert host.take_mismatches == 0
    assert arm.radio == host.radio
    assert arm.ins_tx == host.ins_tx
    frames, dec = decode_all(arm.radio)
    assert dec.crc_failures == 0
    cs = [f.fields for f in frames if f.name == "ControlStatus"]
    states = [c["arm_state"] for c in cs]
    assert 1 in states and states[-1] == 0  # armed, then disarmed after the ramp
    assert max(c["pwm1"] for c in cs) > 1.1e-3  # the rotors ran
    tel = decode_bytes(arm.radio).telemetry
    batches = [f.batch for f in frames if f.batch is not None]
    if not batches:
        assert len(tel) == n
    else:  # every k-th sample, in batches, up to the one the board still holds at the end
        k = max(b.decimation for b in batches)
        print(f"{len(batches)} batches, k <= {k}: {len(tel)} samples of {n} ticks")
        assert len(tel) == sum(b.count for b in batches) and len(tel) >= n / k - 2 * max(b.count for b in batches)


_RUNS: dict = {}


def _run(closed_loop_ticks, arm_image):
    """The emulated run of the tick file on the Cortex-M7 (emulated once per file)."""
    path = closed_loop_ticks[0]
    if str(path) not in _RUNS:
        _RUNS[str(path)] = em.emulate(path, image=arm_image)
    return _RUNS[str(path)]


def _cycles(closed_loop_ticks, arm_image):
    """Instructions of every cycle of the tick file on the emulated Cortex-M7, and the ARM tick."""
    return _run(closed_loop_ticks, arm_image).cycle_instructions.astype(np.int64), closed_loop_ticks[1]


def test_controller_and_allocation_within_ten_percent(closed_loop_ticks, arm_image):
    c, k_arm = _cycles(closed_loop_ticks, arm_image)
    armed = c[k_arm + 10:k_arm + 900]  # rolling, armed (ticks after the ARM)
    before = c[max(0, k_arm - 400):k_arm - 5]  # the same core, disarmed, just before
    # the law's own cost: the median armed cycle minus the median disarmed one; its worst
    # tick: the worst armed cycle minus the core's own budget share seen disarmed
    control_median = int(np.median(armed) - np.median(before))
    control_worst = int(armed.max() - np.median(before))
    print(f"closed loop: disarmed median {int(np.median(before))}, armed median {int(np.median(armed))}, "
          f"worst {int(armed.max())} instructions; controller + allocation median {control_median} "
          f"({100 * control_median / em.STM32_CYCLES_PER_PERIOD:.2f} %), worst {control_worst} "
          f"({100 * control_worst / em.STM32_CYCLES_PER_PERIOD:.2f} %) of 432,000")
    assert 0 < control_median and control_worst <= CONTROL_BUDGET


def test_whole_cycle_within_five_percent(closed_loop_ticks, arm_image):
    """The whole cycle, controller included, within the firmware's budget of 5 %, with a margin:
    every cycle of the run (boot, disarmed, armed, the ramp) at most 4.5 %. On the API batch
    link the receive parsers take a run of bytes per call and the batch frame is packed, summed
    and framed without a per-byte call, so a finished batch, a Reference frame from the laptop
    and a saturated allocation may fall on one tick and still fit."""
    run = _run(closed_loop_ticks, arm_image)
    c, k_arm = _cycles(closed_loop_ticks, arm_image)
    worst = {name: int(np.asarray(v).max()) for name, v in run.per_class.items()}
    print(f"whole cycle: worst {int(c.max())} at cycle {int(c.argmax())} (armed or not), "
          f"{int(c[5:k_arm].max())} disarmed before arming, {int(c[k_arm:].max())} armed; "
          f"{int((c > CORE_BUDGET).sum())} of {len(c)} cycles above 5 %, "
          f"{int((c > CORE_MARGIN).sum())} above 4.5 %; worst per call class {worst}")
    assert int((c > CORE_BUDGET).sum()) == 0
    assert int(c.max()) <= CORE_MARGIN, int(c.max())
