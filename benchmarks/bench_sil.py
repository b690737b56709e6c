"""Speed of the simulated board: the lockstep real-time factor (simulated s per wall s; the
requirement is >= 100x) against the real-time mode measured in the same run (whose factor is 1 when
it holds its 2 ms period), plus the real-time jitter.

Measured in the same run: real time (3 s, the baseline); lockstep in process on the default link
of `rfv sil` (802.15.4, API mode, 0x8B transmit statuses: the board XBee runs inside the C calls,
rfv_board_periods_air) and on the ideal radio (transparent, rfv_board_periods), each a block of
periods at a time (physics, encoder samples, clock records and VN-100 output made for the block);
the same through the file sink of ``rfv sil --out`` (rfv.sil.runner) on both links; the
tick-by-tick reference path (``SimBoard.tick_by_tick``: encoders sampled and the core and the
module called per tick, the same bytes); the physics on the Python rk4_steps instead of the
compiled rfv.model.fast; the physics in a child process. Lockstep factors are the median and the
best of three 4 s runs (the machine is shared: the best is the idle-core figure, the median what a
loaded machine gives), each also in CPU time (simulated s per CPU s of this process: what a quiet
machine's wall time approaches); the load average is printed with them.

    python3 -m pytest benchmarks/bench_sil.py -m slow -s
"""

import os
import statistics
import time

import pytest

from rfv.sil import runner, scenarios
from rfv.sil.air import DEFAULT_RADIO
from rfv.sil.board import SimBoard


def _board(**kw):
    return SimBoard(scenarios.get("yaw-kick").board_config(seed=1, **kw))


CPU = {}  # label -> best factor in CPU time of the last _factors call with that label


def _factors(duration=4.0, repeats=3, tick_by_tick=False, label=None, **kw):
    b = _board(**kw)
    b.tick_by_tick = tick_by_tick
    b.run(0.2)  # library loaded, worker started, first blocks planned
    out, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        b.run(duration)
        out.append(duration / (time.perf_counter() - t0))
        cpu.append(duration / max(time.process_time() - c0, 1e-9))
    b.close()
    if label:
        CPU[label] = max(cpu)
    return statistics.median(out), max(out)


def _runner_factor(tmp_path, name, duration=8.0, **kw):
    """Lockstep through rfv.sil.runner into a FileSink (the `rfv sil --out` path): (wall factor,
    CPU-time factor)."""
    sink = runner.FileSink(tmp_path / f"{name}.bin")
    b = _board(**kw)
    sink.write(b.run(0.2), block=True)
    c0 = time.process_time()
    rep = runner.run(b, sink, duration, realtime=False)
    cpu = duration / max(time.process_time() - c0, 1e-9)
    sink.close()
    b.close()
    return rep.factor, cpu


DEFAULT_LINK = dict(radio=DEFAULT_RADIO, xbee="api")  # `rfv sil`'s link: 802.15.4, API mode, transmit statuses


@pytest.mark.slow
def test_bench_sil_lockstep_factor(tmp_path):
    # baseline: real time, in the same run
    sink = runner.FileSink(tmp_path / "rt.bin")
    b = _board(block=5)
    rt = runner.run(b, sink, 3.0, realtime=True)
    sink.close()
    b.close()
    load = os.getloadavg()[0]
    api_med, api_best = _factors(label="api", **DEFAULT_LINK)
    med, best = _factors(label="default")
    api_run, api_run_cpu = _runner_factor(tmp_path, "api", **DEFAULT_LINK)
    run_ideal, run_ideal_cpu = _runner_factor(tmp_path, "ideal")
    ref_med, ref_best = _factors(tick_by_tick=True, label="ref", **DEFAULT_LINK)
    from rfv.sil import plant
    compiled_min = plant.FAST_MIN_STEPS
    plant.FAST_MIN_STEPS = 1 << 30  # every block on the Python rk4_steps (the same floats)
    try:
        py_med, py_best = _factors(**DEFAULT_LINK)
    finally:
        plant.FAST_MIN_STEPS = compiled_min
    par_med, par_best = _factors(parallel_physics=True, **DEFAULT_LINK)
    j = rt.jitter()
    f = rt.factor
    print(f"\nbench_sil (load average {load:.2f} -> {os.getloadavg()[0]:.2f}; >= 100x required; simulated s per "
          f"wall s, median / best of 3 x 4 s, and per CPU s of this process)\n"
          f"  real time (baseline): {f:.3f}x (tick lateness mean {j['mean_us']:.0f} us, p99 {j['p99_us']:.0f} us)\n"
          f"  lockstep, default link ({DEFAULT_RADIO} API, transmit statuses): {api_med:.1f}x / {api_best:.1f}x "
          f"= {api_med / f:.1f} / {api_best / f:.1f} times the real-time run, CPU time {CPU['api']:.1f}x\n"
          f"  lockstep, ideal radio (transparent): {med:.1f}x / {best:.1f}x = {med / f:.1f} / {best / f:.1f} times "
          f"the real-time run, CPU time {CPU['default']:.1f}x\n"
          f"  through the file sink (rfv.sil.runner, `rfv sil --out`, 8 s), default link: {api_run:.1f}x = "
          f"{api_run / f:.1f} times the real-time run, CPU time {api_run_cpu:.1f}x; ideal radio: {run_ideal:.1f}x, "
          f"CPU time {run_ideal_cpu:.1f}x\n"
          f"  tick-by-tick reference path, default link: {ref_med:.1f}x / {ref_best:.1f}x, CPU time {CPU['ref']:.1f}x "
          f"(block path {api_med / ref_med:.2f}x faster)\n"
          f"  default link with the Python physics instead of the compiled blocks: {py_med:.1f}x / {py_best:.1f}x "
          f"(compiled {api_med / py_med:.2f}x faster); physics in a child process: {par_med:.1f}x / {par_best:.1f}x")


@pytest.mark.slow
def test_bench_sil_realtime_jitter(tmp_path):
    sink = runner.FileSink(tmp_path / "rt.bin")
    b = _board(block=5)
    rep = runner.run(b, sink, 3.0, realtime=True)
    sink.close()
    b.close()
    j = rep.jitter()
    print(f"\nbench_sil: real time 3 s: factor {rep.factor:.3f} (1.000 = held), tick lateness mean "
          f"{j['mean_us']:.0f} us, p99 {j['p99_us']:.0f} us, max {j['max_us']:.0f} us, "
          f"{j['late_ticks']} ticks later than one period")
