"""`rfv firmware emulate`: records a simulated-board scenario into a tick file, replays it on the
ARM image in QEMU (rfv.firmware.emulate) and prints the decoded stream and the cycle costs."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from rfv.cli._paths import add_overwrite
from rfv.errors import RfvError
from rfv.firmware import tickfile
from rfv.firmware.emulate import (CALL_CLASSES, ICOUNT_SHIFT, MODES, STM32_CYCLES_PER_PERIOD, EmulationResult,
                                  emulate, ensure_image, find_qemu, profile)

FAULTS = ("none", "vn-crc", "vn-silent", "encoder-glitch")
BUDGET_FRACTION = 0.05


def add_cli(subparsers) -> None:
    """Adds ``emulate`` to the subcommands of ``rfv firmware`` (host/rfv/cli/firmware.py)."""
    from rfv.sil.scenarios import SCENARIOS

    p = subparsers.add_parser(
        "emulate", help="run the ARM build on an emulated Cortex-M7 (QEMU) and show the stream",
        description="Runs the simulated board's SCENARIO, records every firmware-core call to a "
                    "tick file, replays it on the ARM image in QEMU mps2-an500 and shows the "
                    "decoded radio stream and the cost of every 2 ms cycle (docs/emulation.md).")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--scenario", choices=sorted(SCENARIOS), default="yaw-kick",
                     help="simulated-board scenario (default yaw-kick)")
    src.add_argument("--ticks", type=Path, metavar="FILE", help="emulate this tick file instead")
    p.add_argument("--duration", type=float, default=2.0, metavar="S",
                   help="simulated time of the scenario [s] (default 2)")
    p.add_argument("--fault", choices=FAULTS, default="none",
                   help="inject a fault: VN-100 CRC errors (30%% of packets in the middle third), "
                        "a silent VN-100 (middle third), or an encoder jump at one third")
    p.add_argument("--xbee", choices=("transparent", "api"), default="transparent", help="firmware XBee mode")
    p.add_argument("--seed", type=int, default=0, help="random seed of the simulated sensors")
    p.add_argument("--mode", choices=sorted(MODES), default="measured",
                   help="measured: the emulated instruction counts are the CPU samples behind "
                        "Status.cpu_load (default); recorded: the tick file's samples")
    p.add_argument("--compare", action="store_true",
                   help="also replay the host build with the same inputs and compare the bytes")
    p.add_argument("--save-ticks", type=Path, metavar="FILE", help="keep the recorded tick file")
    p.add_argument("--out", type=Path, metavar="FILE", help="write the emulated radio bytes to FILE")
    add_overwrite(p)
    p.add_argument("--profile", action="store_true",
                   help="also print the instructions per function (slow: QEMU logs every block)")
    p.set_defaults(func=cli_run)


def record_scenario(name: str, path: Path, duration: float, fault: str = "none", seed: int = 0,
                    xbee: str = "transparent") -> Path:
    """Runs the simulated board (rfv.sil.board.SimBoard) through scenario `name` for `duration`
    seconds with an optional fault, recording its core calls into the tick file `path`."""
    from rfv.sil import scenarios
    from rfv.sil.board import SimBoard
    from rfv.sil.sensors.vn100 import Vn100Faults

    sc = scenarios.get(name)
    a, b = duration / 3, 2 * duration / 3
    extra: dict = {}
    if fault == "vn-crc":
        extra["vn_faults"] = Vn100Faults(crc_error_windows=[(a, b)], crc_error_probability=0.3)
    elif fault == "vn-silent":
        extra["vn_faults"] = Vn100Faults(silent_windows=[(a, b)])
    elif fault == "encoder-glitch":
        extra["glitches"] = [(1, a, 2000, False)]
    elif fault != "none":
        raise RfvError(f"unknown fault {fault!r} (one of {', '.join(FAULTS)})")
    cfg = sc.board_config(seed=seed, xbee=xbee, tickfile=path,
                          meta={"fault": fault, "seed": seed, "duration": duration}, **extra)
    board = SimBoard(cfg)
    try:
        board.run(duration)
    finally:
        board.close()
    return path


def _pct(instructions: float) -> str:
    return f"{100.0 * instructions / STM32_CYCLES_PER_PERIOD:.2f} %"


def summary_lines(result: EmulationResult) -> list[str]:
    """The decoded stream and the cycle costs of one run, as printed by the command."""
    from rfv.protocol.bulk import decode_bytes
    from rfv.protocol.generated import InsState

    d = decode_bytes(result.radio)
    names: dict[str, int] = {"Telemetry": len(d.telemetry), "Status": len(d.status)}
    for o in d.other:
        names[o["name"]] = names.get(o["name"], 0) + 1
    lines = [f"radio: {len(result.radio)} bytes ({d.mode}), " + ", ".join(f"{n} {k}" for k, n in names.items())
             + f"; {d.crc_failures} CRC failures, {d.seq_gaps} frames lost"]
    t = d.telemetry
    if len(t):
        lines.append("")
        lines.append(f"{'Telemetry':<16}{'min':>12}{'mean':>12}{'max':>12}  unit")
        units = {"t_board": "s", "sigma": "rad", "gamma": "rad", "alpha": "rad", "theta1": "rad",
                 "theta2": "rad", "wx": "rad/s", "wy": "rad/s", "wz": "rad/s", "sigma_dot": "rad/s",
                 "alpha_dot": "rad/s", "yF_dot": "m/s", "sigma_dot_odom": "rad/s"}
        for col, unit in units.items():
            if col in t.dtype.names:
                v = t[col].astype(float)
                lines.append(f"{col:<16}{v.min():>12.4f}{v.mean():>12.4f}{v.max():>12.4f}  {unit}")
        flags = [f for f in ("ins_fresh", "wheel_contact", "saturated", "ins_fault", "encoder_glitch",
                             "streaming_restarted") if f in t.dtype.names]
        lines.append("flags set in:   " + ", ".join(f"{f} {int(np.count_nonzero(t[f]))}" for f in flags)
                     + f" (of {len(t)} frames)")
    for s in d.status:
        state = InsState(s["ins_state"]).name if s["ins_state"] in InsState._value2member_map_ else s["ins_state"]
        lines.append(f"Status at {s['uptime']:.3f} s: ins {state}, cpu_load {100 * s['cpu_load']:.2f} %, "
                     f"max {100 * s['cpu_load_max']:.2f} %, VN-100 CRC errors {s['ins_crc_errors']}, "
                     f"stale {s['ins_stale']}, encoder glitches {s['encoder_glitches']}, "
                     f"TX drops {s['tx_drops']}")
    c = result.cycle_instructions
    k = int(np.argmax(c))
    parts = ", ".join(f"{name} {int(result.per_class[name][k])}" for name in CALL_CLASSES
                      if result.per_class[name][k])
    lines += ["", f"cost per 2 ms cycle, instructions (fraction of the STM32F767's 432,000 cycles; "
                  f"instructions stand in for cycles):",
              f"  median {int(np.median(c))} ({_pct(np.median(c))}), 99th percentile "
              f"{int(np.percentile(c, 99))} ({_pct(np.percentile(c, 99))}), worst {int(c[k])} ({_pct(c[k])}) "
              f"at tick {k}: {parts}",
              f"  budget {100 * BUDGET_FRACTION:.0f} %: {'met' if c.max() <= BUDGET_FRACTION * STM32_CYCLES_PER_PERIOD else 'EXCEEDED'}",
              f"stack used: {result.stack_used} of {result.stack_size} bytes"]
    return lines


def cli_run(args) -> int:
    import math
    import os
    import time

    from rfv.cli._paths import atomic_output, output_file

    if args.ticks is None and (not math.isfinite(args.duration) or not 0 < args.duration <= 60):
        raise RfvError(f"--duration must be in (0, 60] s, got {args.duration}")
    if args.out is not None:
        output_file(args.out, overwrite=args.overwrite, inputs=[args.ticks])
    if args.save_ticks is not None:
        output_file(args.save_ticks, overwrite=args.overwrite, inputs=[args.ticks])
        if args.out is not None and os.path.abspath(args.out) == os.path.abspath(args.save_ticks):
            raise RfvError(f"{args.out}: --out and --save-ticks name the same file")
    find_qemu()
    image = ensure_image()
    with tempfile.TemporaryDirectory(prefix="rfv-emulate-cli-") as tmp:
        if args.ticks is not None:
            path = args.ticks
            tickfile.read(path)
            what = f"tick file {path}"
        else:
            path = args.save_ticks or Path(tmp) / f"{args.scenario}.ticks"
            if not path.parent.is_dir():
                raise RfvError(f"{path}: directory {path.parent} does not exist")
            record_scenario(args.scenario, path, args.duration, args.fault, args.seed, args.xbee)
            what = f"scenario {args.scenario}, {args.duration:g} s, fault {args.fault}"
        t0 = time.perf_counter()
        result = emulate(path, mode=args.mode, image=image)
        wall = time.perf_counter() - t0
        print(f"{what}: {result.ticks} ticks, {path.stat().st_size} bytes of tick inputs"
              + (f" (saved: {path})" if args.save_ticks or args.ticks else ""))
        print(f"emulated Cortex-M7 (QEMU mps2-an500, {image.name}, -icount shift={ICOUNT_SHIFT}, "
              f"CPU samples {args.mode}): {wall:.2f} s")
        for line in summary_lines(result):
            print(line)
        status = 0
        if args.compare:
            costs = result.cycle_instructions if args.mode == "measured" else None
            host = tickfile.replay_host(path, cpu_costs=costs)
            if host.radio == result.radio and host.ins_tx == result.ins_tx:
                print(f"host build: identical bytes ({len(host.radio)} radio, {len(host.ins_tx)} to the VN-100)")
            else:
                n = next((i for i, (x, y) in enumerate(zip(host.radio, result.radio)) if x != y),
                         min(len(host.radio), len(result.radio)))
                print(f"host build: DIFFERENT bytes (radio {len(host.radio)} vs {len(result.radio)}, "
                      f"first difference at byte {n})")
                status = 1
        if args.out is not None:
            with atomic_output(args.out) as out_tmp:
                out_tmp.write_bytes(result.radio)
            print(f"radio bytes written to {args.out}")
        if args.profile:
            print("\ninstructions per function (whole run, incl. the runner's own work):")
            prof = profile(path, image)
            total = sum(n for _, n in prof) or 1
            for name, n in prof[:20]:
                print(f"  {n:>11} {100 * n / total:5.1f} %  {name}")
    return status
