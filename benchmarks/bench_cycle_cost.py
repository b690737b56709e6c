"""Cost of the firmware core's 2 ms cycle on the emulated Cortex-M7 (QEMU mps2-an500).

Prints, for every scenario, the median, 99th percentile and worst instructions per cycle as a
fraction of the STM32F767's 432,000 cycles per 2 ms period (216 MHz), against the 5% target,
split by call class (feeds, polls, tick, takes), and the baseline measured in the same run: the
fault-free scenario of the same source, so each fault's extra cost is a ratio.

INSTRUCTIONS STAND IN FOR CYCLES. QEMU counts executed instructions exactly (-icount), but the
M7 is not one cycle per instruction: it dual-issues many integer pairs (down to ~0.5 cycle per
instruction), a double-precision divide or square root takes tens of cycles, and with the
NUCLEO image's code at 0x08000000 (AXIM) fetched through 7 flash wait states with the L1 caches
off, taken branches and libm calls stall. The true cycle count may be about 0.5x to 3x the
instruction count (docs/emulation.md); measure on the board (Status.cpu_load from the DWT cycle
counter) to close that gap.

    python3 -m pytest benchmarks/bench_cycle_cost.py -m slow -s
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rfv.firmware import emulate as em
from rfv.firmware import tickfile as tf

REPO = Path(__file__).resolve().parents[1]
PERIOD = em.STM32_CYCLES_PER_PERIOD
BUDGET = 0.05

# simulated-board scenario, fault, duration [s]
SIM_RUNS = [
    ("yaw-kick", "none", 10.0),
    ("yaw-kick", "vn-silent", 10.0),
    ("gyroscopic", "none", 8.0),
    ("straight-roll", "none", 5.0),
    ("straight-roll", "vn-crc", 5.0),
    ("straight-roll", "encoder-glitch", 5.0),
    ("lift-off", "none", 1.5),
]


def _pct(x: float) -> str:
    return f"{100 * x / PERIOD:5.2f}%"


def _packets_per_cycle(states: np.ndarray) -> np.ndarray:
    parsed = states["ins_packets"].astype(np.int64) + states["ins_crc_errors"].astype(np.int64)
    d = np.diff(np.concatenate([[0], parsed]))
    restarted = d < 0  # a core reset restarts the counters
    d[restarted] = parsed[restarted]
    return d


@pytest.mark.slow
def test_cycle_cost(tmp_path):
    # the recording `rfv firmware emulate --scenario NAME --fault F` makes (its figures are these)
    from rfv.cli._emulate import record_scenario

    image = em.ensure_image()
    runs = []
    for name, fault, duration in SIM_RUNS:
        path = record_scenario(name, tmp_path / f"{name}-{fault}.ticks", duration, fault)
        runs.append((f"sim {name} {fault}", name, fault, path))
    import tickgen as gen
    for name, sc in gen.SCENARIOS.items():
        sc.duration_s = max(sc.duration_s, 4.0)
        path = tmp_path / f"gen-{name}.ticks"
        gen.record(sc).writer.save(path)
        runs.append((f"gen {name}", "gen", "none" if name == "nominal" else name, path))

    print(f"\ncost per 2 ms cycle on the emulated Cortex-M7, instructions (fraction of {PERIOD:,} "
          f"cycles = STM32F767 at 216 MHz; target <= {100 * BUDGET:.0f}%)")
    print("instructions stand in for cycles: the real M7 count may be ~0.5x..3x (see module docstring)\n")
    head = f"{'run':<34}{'ticks':>6}{'median':>16}{'p99':>16}{'worst':>16}   worst split (feed/poll/tick/take)"
    print(head)
    print("-" * len(head))
    worst_all, medians, baseline = 0, [], {}
    per_packet = []
    emu_wall = host_wall = 0.0
    ticks_total = 0
    results = {}
    for label, source, fault, path in runs:
        t0 = time.perf_counter()
        r = em.emulate(path, mode="measured", image=image, states=True)
        emu_wall += time.perf_counter() - t0
        t0 = time.perf_counter()
        host = tf.replay_host(path, cpu_costs=r.cycle_instructions)
        host_wall += time.perf_counter() - t0
        assert host.radio == r.radio  # the numbers below belong to a build that matches the host
        ticks_total += r.ticks
        c = r.cycle_instructions
        k = int(np.argmax(c))
        split = "/".join(str(int(r.per_class[n][k])) for n in ("feed", "poll", "tick", "take"))
        print(f"{label:<34}{r.ticks:>6}{int(np.median(c)):>9} {_pct(np.median(c))}"
              f"{int(np.percentile(c, 99)):>9} {_pct(np.percentile(c, 99))}{int(c[k]):>9} {_pct(c[k])}   {split}")
        worst_all = max(worst_all, int(c.max()))
        medians.append(float(np.median(c)))
        results[label] = (source, fault, int(c.max()))
        if fault == "none":
            baseline[source] = int(c.max())
        n_pkt = _packets_per_cycle(r.states)
        polls = r.per_class["poll"] + r.per_class["tick"]
        if np.ptp(n_pkt) > 0:
            slope, intercept = np.polyfit(n_pkt, polls, 1)
            per_packet.append((label, slope, intercept))

    print()
    print(f"worst cycle over all runs: {worst_all} instructions = {_pct(worst_all)} of the period "
          f"({'within' if worst_all <= BUDGET * PERIOD else 'OVER'} the {100 * BUDGET:.0f}% target); "
          f"median of the medians {int(np.median(medians))} = {_pct(np.median(medians))}")
    print("worst cycle of each fault run relative to its fault-free baseline measured in this run:")
    for label, (source, fault, worst) in results.items():
        if fault != "none" and source in baseline:
            print(f"  {label:<34} {worst / baseline[source]:5.2f} x")
    if per_packet:
        print("poll+tick instructions per cycle ~ a + b x (VN-100 packets parsed in the cycle), fitted per run:")
        for label, slope, intercept in per_packet:
            print(f"  {label:<34} b = {slope:7.0f} per packet, a = {intercept:7.0f}")
    print(f"emulation: {ticks_total} ticks in {emu_wall:.2f} s of QEMU "
          f"({1e6 * emu_wall / ticks_total:.0f} us per cycle); host replay of the same ticks "
          f"{host_wall:.2f} s ({1e6 * host_wall / ticks_total:.0f} us per cycle, ctypes included)")


#: The closed loop (boot, ARM, 2 s rolling and turning, DISARM, the ramp) on the simulated board's
#: default transparent link and on the firmware's default, TelemetryBatch frames in XBee API mode
#: sized for 802.15.4 (tests/emulation/test_closed_loop.py asserts the budget on both).
CLOSED_LOOP_LINKS = {"transparent": {}, "api-802.15.4": dict(xbee="api", radio="802.15.4", laptop_api=False)}


@pytest.mark.slow
def test_closed_loop_cycle_cost(tmp_path):
    """Worst cycle armed and disarmed on both links, by call class, with the ratio of the API
    batch link's worst armed cycle to the transparent link's (the baseline, measured in this run:
    the same firmware and trajectory, one Telemetry frame per period and no XBee framing)."""
    from closedloop import record_closed_loop

    image = em.ensure_image()
    print(f"\nclosed loop on the emulated Cortex-M7, instructions per 2 ms cycle (of {PERIOD:,}; "
          f"budget {int(BUDGET * PERIOD):,} = 5 %, test margin {int(0.045 * PERIOD):,} = 4.5 %)")
    head = (f"{'link':<16}{'ticks':>6}{'disarmed worst':>16}{'armed median':>14}{'armed worst':>13}"
            f"{'> 5 %':>7}{'> 4.5 %':>9}   worst split (feed/poll/tick/take)")
    print(head)
    print("-" * len(head))
    worst_armed = {}
    for link, board in CLOSED_LOOP_LINKS.items():
        path, k_arm, _n = record_closed_loop(tmp_path / f"closed-loop-{link}.ticks", **board)
        r = em.emulate(path, image=image)
        c = r.cycle_instructions.astype(np.int64)
        armed = c[k_arm:]
        k = int(np.argmax(c))
        split = "/".join(str(int(r.per_class[n][k])) for n in ("feed", "poll", "tick", "take"))
        worst_armed[link] = int(armed.max())
        print(f"{link:<16}{r.ticks:>6}{int(c[5:k_arm].max()):>9} {_pct(c[5:k_arm].max())}"
              f"{int(np.median(armed)):>14}{int(armed.max()):>6} {_pct(armed.max())}"
              f"{int((c > BUDGET * PERIOD).sum()):>7}{int((c > 0.045 * PERIOD).sum()):>9}   {split}")
    ratio = worst_armed["api-802.15.4"] / worst_armed["transparent"]
    print(f"worst armed cycle, API batch link / transparent link (baseline, this run): {ratio:.2f} x")
