"""Memory of `rfv sil --lockstep` against its duration: peak resident set size (ru_maxrss of
the process, from wait4) of a 1-minute run and of a long run (1 hour by default; set
RFV_BENCH_MEMORY_LONG_S, e.g. 600, when the hour takes too long on a loaded machine), both
without --truth, and of a run with --truth (streamed to the file; as long as the long run, or
RFV_BENCH_MEMORY_TRUTH_S). The requirement: the
long run within 20 % of the 1-minute run. Prints the load average and the lockstep speed.

    python3 -m pytest benchmarks/bench_sil_memory.py -m slow -s
"""

import os
import subprocess
import sys
import time

import pytest

from hostsupport import REPO, RFV_MAIN, rfv_env


def _peak_rss_mb(tmp_path, duration: float, truth: bool) -> tuple[float, float]:
    out = tmp_path / f"run-{duration:g}-{int(truth)}.bin"
    args = ["sil", "--lockstep", "--duration", f"{duration:g}", "--out", str(out)]
    if truth:
        args += ["--truth", str(tmp_path / f"truth-{duration:g}.csv")]
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-c", RFV_MAIN, *args], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, env=rfv_env(), cwd=REPO)
    try:
        _, status, usage = os.wait4(p.pid, 0)
    except BaseException:  # interrupted or timed out: stop our child
        p.kill()
        p.wait()
        raise
    wall = time.perf_counter() - t0
    err = p.stderr.read().decode()
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    assert p.returncode == 0, err
    out.unlink()
    return usage.ru_maxrss / 1024.0, duration / wall  # ru_maxrss is in KiB on Linux


@pytest.mark.slow
@pytest.mark.timeout(4 * 3600)  # the hour of lockstep: minutes on an idle machine, more on a busy one
def test_bench_sil_lockstep_memory_is_flat(tmp_path):
    long_s = float(os.environ.get("RFV_BENCH_MEMORY_LONG_S", "3600"))
    print(f"\nload average {os.getloadavg()[0]:.2f}")
    short, f_short = _peak_rss_mb(tmp_path, 60.0, truth=False)
    print(f"rfv sil --lockstep  60 s, no --truth: peak RSS {short:7.1f} MB ({f_short:.0f}x real time)")
    long, f_long = _peak_rss_mb(tmp_path, long_s, truth=False)
    print(f"rfv sil --lockstep {long_s:g} s, no --truth: peak RSS {long:7.1f} MB ({f_long:.0f}x real time)"
          f" = {long / short:.3f} x the 60 s run")
    truth_s = float(os.environ.get("RFV_BENCH_MEMORY_TRUTH_S", long_s))
    with_truth, f_truth = _peak_rss_mb(tmp_path, truth_s, truth=True)
    print(f"rfv sil --lockstep {truth_s:g} s, --truth streamed: peak RSS {with_truth:7.1f} MB "
          f"({f_truth:.0f}x real time) = {with_truth / short:.3f} x the 60 s run")
    print(f"load average {os.getloadavg()[0]:.2f}"
          + ("" if long_s >= 3600 else f" (long run {long_s:g} s, not the hour: "
                                        "RFV_BENCH_MEMORY_LONG_S)"))
    assert long <= 1.2 * short
    assert with_truth <= 1.2 * short
