"""`rfv sil`: the simulated board (physics model + simulated VN-100 and encoders + the real
firmware core) streaming its radio bytes onto a pseudo-terminal, or into a file.

The first line printed is the port path (or the output file), so `rfv live --port PATH` or
`rfv record --port PATH` open it like a USB port. See docs/sil.md.
"""

from __future__ import annotations

import math
import sys

from rfv.cli._paths import add_overwrite, atomic_output, output_file
from rfv.errors import RfvError

#: Longest finite --duration [s].
MAX_DURATION_S = 86400.0

IC_OPTIONS = (("--sigma0", "sigma0", "yaw sigma [rad]"), ("--sigma-dot0", "sigma_dot0", "yaw rate [rad/s]"),
              ("--alpha0", "alpha0", "pitch alpha [rad]"), ("--alpha-dot0", "alpha_dot0", "pitch rate [rad/s]"),
              ("--v0", "v0", "forward speed yF_dot [m/s]"))


def register(subparsers) -> None:
    p = subparsers.add_parser("sil", help="run the simulated board onto a pseudo-terminal (or a file)",
                              description=" ".join(__doc__.split("\n\n")[0].split()))
    from rfv.sil.air import PROFILE_NAMES
    from rfv.sil.scenarios import SCENARIOS

    p.add_argument("--scenario", default="yaw-kick", choices=sorted(SCENARIOS),
                   help="what the vehicle does (default yaw-kick): " +
                        "; ".join(f"{n}: {s.doc}" for n, s in sorted(SCENARIOS.items())))
    p.add_argument("--params", default=None, metavar="set1|set2|FILE.toml",
                   help="parameter set (default: the scenario's)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--realtime", dest="realtime", action="store_true", default=True,
                      help="one 2 ms period per 2 ms of wall time, jitter reported (default)")
    mode.add_argument("--lockstep", dest="realtime", action="store_false",
                      help="as fast as possible, paced by the reader of the port; deterministic for a seed")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated time [s] (default: the scenario's; 0: until interrupted)")
    p.add_argument("--xbee", choices=("transparent", "api", "api-escaped"), default=None,
                   help="firmware XBee mode (api-escaped: API mode 2); in API modes the laptop XBee delivers 0x90 "
                        "receive frames (default: the firmware's default configuration, API mode 1, on a real "
                        "radio profile; transparent on ideal)")
    p.add_argument("--radio", choices=PROFILE_NAMES, default=None, metavar="PROFILE",
                   help="air link between the XBees: " + ", ".join(PROFILE_NAMES) +
                        " (default: the profile the firmware's default configuration is built for, "
                        "802.15.4; ideal: the UART only, single Telemetry frames; docs/sil.md, Radio profiles)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="random seed of sensor noise and faults (default 0)")
    p.add_argument("--out", metavar="FILE", help="write the byte stream to FILE instead of a pseudo-terminal")
    p.add_argument("--truth", metavar="FILE.csv", help="write the simulated truth (rfv sim's columns, then z gamma ...)")
    p.add_argument("--tickfile", metavar="FILE", help="record every firmware-core call (rfv.firmware.tickfile)")
    p.add_argument("--substeps", type=int, default=1, metavar="N", help="RK4 steps per 2 ms period (default 1)")
    p.add_argument("--vn-baud", type=int, default=None, metavar="B",
                   help="the simulated VN-100 was set up and saved at this baud (default: as from the "
                        "factory, 115200; the firmware finds it and switches it to its ins_baud)")
    from rfv.sil.injections import INJECTIONS
    p.add_argument("--inject", action="append", choices=sorted(INJECTIONS), default=[], metavar="FAULT",
                   help="put a fault on the simulated board (repeatable): " +
                        "; ".join(f"{k}: {v}" for k, v in sorted(INJECTIONS.items())))
    add_overwrite(p)
    for opt, dest, what in IC_OPTIONS:
        p.add_argument(opt, dest=dest, type=float, default=None, metavar="VALUE",
                       help=f"initial {what} (default: the scenario's)")
    from rfv.cli import _faults
    _faults.add_options(p)
    p.set_defaults(func=run)


def default_radio() -> str:
    """The radio profile the firmware's default configuration is built for (rfv.sil.air)."""
    from rfv.firmware.core import default_config
    from rfv.sil.air import radio_of_config

    return radio_of_config(default_config())


def default_xbee() -> str:
    """The --xbee name of the firmware's default xbee_mode."""
    from rfv.firmware.core import default_config
    from rfv.sil.board import XBEE_MODES

    mode = int(default_config().xbee_mode)
    return next(name for name, v in XBEE_MODES.items() if v == mode)


def board_config_from_args(args):
    from rfv.model.simulate import check_initial_state
    from rfv.sil import scenarios

    sc = scenarios.get(args.scenario)
    ics = {}
    for _, dest, _ in IC_OPTIONS:
        v = getattr(args, dest, None)
        if v is not None and not math.isfinite(v):
            raise RfvError(f"--{dest.replace('_', '-')} must be a finite number, got {v}")
        ics[dest] = v
    if args.substeps < 1 or args.substeps > 64:
        raise RfvError(f"--substeps must be 1..64, got {args.substeps}")
    if args.radio is None:
        args.radio = default_radio()
    if args.xbee is None:
        args.xbee = "transparent" if args.radio == "ideal" else default_xbee()
    if not 0 <= args.seed < 2**32:
        raise RfvError(f"--seed must be 0..{2**32 - 1}, got {args.seed}")
    from rfv.sil.injections import board_keywords

    faults = board_keywords(getattr(args, "inject", []))
    firmware = faults.pop("firmware", None)
    from rfv.cli import _faults
    faults = _faults.merge(_faults.board_fields(args), faults)
    from rfv.sil.board import LOCKSTEP_BLOCK
    from rfv.sil.sensors.vn100 import Vn100Setup

    # the VN-100 as it comes from the factory (115200 baud): what a first contact meets
    vn = Vn100Setup.configured(int(args.vn_baud)) if args.vn_baud else Vn100Setup()
    cfg = sc.board_config(args.params, initial=ics, seed=args.seed, substeps=args.substeps, xbee=args.xbee,
                          radio=args.radio, tickfile=args.tickfile, block=1 if args.realtime else LOCKSTEP_BLOCK,
                          firmware=firmware, vn_setup=vn, **faults)
    check_initial_state(cfg.s0)
    duration = sc.duration if args.duration is None else args.duration
    if not math.isfinite(duration) or duration < 0:
        raise RfvError(f"--duration must be >= 0 s, got {duration}")
    from rfv.sil.board import PERIOD_S
    if 0 < duration < PERIOD_S:
        raise RfvError(f"--duration {duration:g} s is shorter than one {PERIOD_S * 1e3:g} ms period: "
                       "nothing would be simulated")
    if duration > MAX_DURATION_S:
        raise RfvError(f"--duration must be at most {MAX_DURATION_S:g} s (a day; 0 runs until "
                       f"interrupted), got {duration:g}")
    return cfg, duration


def run(args) -> int:
    import contextlib
    import dataclasses

    from rfv.sil import runner
    from rfv.sil.board import SimBoard
    from rfv.sil.plant import TRUTH_COLUMNS

    cfg, duration = board_config_from_args(args)
    inputs = [args.params]
    named = [(opt, v) for opt, v in (("--out", args.out), ("--truth", args.truth),
                                     ("--tickfile", args.tickfile)) if v]
    for k, (opt, v) in enumerate(named):
        for opt2, v2 in named[k + 1:]:
            if output_file_same(v, v2):
                raise RfvError(f"{v}: {opt} and {opt2} name the same file")
    out = output_file(args.out, overwrite=args.overwrite, inputs=inputs) if args.out else None
    truth = (output_file(args.truth, ".csv", overwrite=args.overwrite, inputs=inputs)
             if args.truth else None)
    tick = output_file(args.tickfile, overwrite=args.overwrite, inputs=inputs) if args.tickfile else None
    if duration == 0 and not args.realtime:
        raise RfvError("--duration 0 (run until interrupted) needs --realtime")
    if duration == 0 and truth is not None:
        raise RfvError("--truth needs a finite --duration")
    # every output goes to a temporary file beside it, renamed when the run is over (an
    # interrupted run keeps what it made: the stream and truth up to the interruption)
    with contextlib.ExitStack() as outputs:
        out_tmp = outputs.enter_context(atomic_output(out)) if out else None
        truth_tmp = outputs.enter_context(atomic_output(truth)) if truth else None
        tick_tmp = outputs.enter_context(atomic_output(tick)) if tick else None
        if tick_tmp is not None:
            cfg = dataclasses.replace(cfg, tickfile=str(tick_tmp))
        return _run(args, cfg, duration, runner, SimBoard, TRUTH_COLUMNS, out, out_tmp, truth_tmp)


def output_file_same(a: str, b: str) -> bool:
    import os
    return os.path.abspath(a) == os.path.abspath(b)


def _run(args, cfg, duration, runner, SimBoard, columns, out, out_tmp, truth_tmp) -> int:
    board = SimBoard(cfg)
    truth_csv = None
    try:
        truth_csv = runner.TruthCsv(truth_tmp, columns) if truth_tmp is not None else None
        board.stream_truth(truth_csv)  # nothing kept in memory: flat over any duration
        sink = runner.FileSink(out_tmp) if out_tmp is not None else runner.PtySink()
    except BaseException:
        board.close()
        if truth_csv is not None:
            truth_csv.close()
        raise
    print(out if out is not None else sink.path, flush=True)
    mode = "real time" if args.realtime else "lockstep"
    print(f"rfv sil: scenario {args.scenario}, {mode}, xbee {args.xbee}, radio {args.radio}, seed {args.seed}, "
          f"{'until interrupted' if duration == 0 else f'{duration:g} s'}", file=sys.stderr, flush=True)
    try:
        if not args.realtime and out is None:
            print(f"rfv sil: lockstep: waiting for a host to open {sink.path}", file=sys.stderr, flush=True)
            sink.wait_for_host()
        rep = runner.run(board, sink, None if duration == 0 else duration, args.realtime)
    except KeyboardInterrupt:  # while waiting for the host
        rep = None
    finally:
        try:
            sink.close()
            st = board.state()
            link = board.core_obj.link_state()
            board.close()
        finally:
            if truth_csv is not None:
                truth_csv.close()
    if rep is not None:
        print(f"rfv sil: {rep.summary()}", file=sys.stderr)
    print(f"rfv sil: firmware: ins_state {st['ins_state']}, {st['telemetry_sent']} telemetry samples encoded, "
          f"{st['ins_crc_errors']} VN-100 CRC errors, {st['encoder_glitches']} encoder glitches, "
          f"{st['tx_drops']} TX drops", file=sys.stderr)
    if board.fw_config.link_rf_payload:
        ls = link
        print(f"rfv sil: link: {ls['samples_taken']} samples taken, {ls['samples_not_sent']} not sent (decimation, "
              f"now k = {ls['decimation']}), {ls['samples_queued']} queued, {ls['samples_dropped']} dropped at the "
              f"MCU, in batches of at most {board.fw_config.link_rf_payload} bytes", file=sys.stderr)
    m = board.radio.module
    if m is not None and board.t > 0:
        print(f"rfv sil: radio {args.radio}: {m.packets} RF packets, air busy {100 * m.utilisation(board.t):.1f} %, "
              f"{m.bytes_dropped} bytes dropped in the XBee, {m.status_failed} failed transmit statuses, "
              f"CTS held the UART in {board.cts_waits} periods", file=sys.stderr)
    return 0 if rep is not None else 130
