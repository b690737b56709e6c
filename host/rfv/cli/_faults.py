"""The simulated board's faults as `rfv sil` options (units in the help), and their translation
into rfv.sil.board.BoardConfig fields. Times are board time [s] since the run's start."""

from __future__ import annotations

import argparse
import math


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{what}: {text} is not finite")
    return value


def time_window(text: str) -> tuple[float, float]:
    """START:END [s] of board time, 0 <= START < END."""
    start, sep, end = text.partition(":")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected START:END in seconds, not {text!r}")
    a, b = _number(start, "window start"), _number(end, "window end")
    if not 0 <= a < b:
        raise argparse.ArgumentTypeError(f"window {text}: need 0 <= START < END [s]")
    return a, b


def probability(text: str) -> float:
    p = _number(text, "probability")
    if not 0.0 <= p <= 1.0:
        raise argparse.ArgumentTypeError(f"probability must be within 0..1, not {text}")
    return p


def board_time(text: str) -> float:
    t = _number(text, "time")
    if t < 0:
        raise argparse.ArgumentTypeError(f"time must be >= 0 s, not {text}")
    return t


def glitch(text: str) -> tuple[int, float, int]:
    """WHEEL:T:COUNTS: wheel 1 or 2, board time [s], spurious counts (non-zero, signed)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected WHEEL:T:COUNTS (e.g. 1:0.8:40), not {text!r}")
    try:
        wheel, counts = int(parts[0]), int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: WHEEL and COUNTS are whole numbers") from None
    if wheel not in (1, 2):
        raise argparse.ArgumentTypeError(f"{text!r}: wheel must be 1 or 2")
    if counts == 0:
        raise argparse.ArgumentTypeError(f"{text!r}: COUNTS must not be 0")
    return wheel, board_time(parts[1]), counts


def add_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("faults of the simulated board",
                             "Times are board time [s] since the start; repeat an option for several "
                             "windows or events. Each fault shows in the decoded stream as noted.")
    g.add_argument("--vn-crc-errors", type=time_window, action="append", default=[], metavar="START:END",
                   help="VN-100 binary packets sent with a corrupted CRC from START to END [s] "
                        "(counted in Status ins_crc_errors)")
    g.add_argument("--vn-crc-error-rate", type=probability, default=0.0, metavar="P",
                   help="probability [0..1] that any VN-100 packet has a bad CRC (default 0)")
    g.add_argument("--vn-silent", type=time_window, action="append", default=[], metavar="START:END",
                   help="the VN-100 sends nothing from START to END [s] (telemetry flag ins_fresh "
                        "drops, Status ins_stale counts)")
    g.add_argument("--encoder-glitch", type=glitch, action="append", default=[], metavar="WHEEL:T:COUNTS",
                   help="COUNTS spurious encoder counts (x4 decoding) on wheel 1|2 at T [s], kept "
                        "(a step; Status encoder_glitches counts implausible steps)")
    g.add_argument("--encoder-spike", type=glitch, action="append", default=[], metavar="WHEEL:T:COUNTS",
                   help="as --encoder-glitch, removed again one 2 ms period later (a transient)")
    g.add_argument("--radio-loss", type=time_window, action="append", default=[], metavar="START:END",
                   help="every radio byte from START to END [s] is lost (frames missing: sequence gaps)")
    g.add_argument("--byte-loss", type=probability, default=0.0, metavar="P",
                   help="probability [0..1] that a radio byte is lost (default 0; frames fail their CRC)")
    g.add_argument("--byte-corruption", type=probability, default=0.0, metavar="P",
                   help="probability [0..1] that a radio byte arrives with a flipped bit (default 0)")
    g.add_argument("--reset", type=board_time, action="append", default=[], metavar="T",
                   help="the MCU resets at T [s] (the board clock and sequence restart: a board restart)")


def board_fields(args) -> dict:
    """BoardConfig keyword arguments for the fault options in `args`."""
    from rfv.sil.radio import LinkFaults
    from rfv.sil.sensors.vn100 import Vn100Faults

    glitches = [(w, t, c, False) for w, t, c in args.encoder_glitch]
    glitches += [(w, t, c, True) for w, t, c in args.encoder_spike]
    return {
        "vn_faults": Vn100Faults(crc_error_windows=list(args.vn_crc_errors),
                                 crc_error_probability=args.vn_crc_error_rate,
                                 silent_windows=list(args.vn_silent)),
        "link_faults": LinkFaults(loss_windows=list(args.radio_loss), byte_loss_probability=args.byte_loss,
                                  corrupt_probability=args.byte_corruption),
        "glitches": sorted(glitches, key=lambda g: g[1]),
        "resets": sorted(args.reset),
    }


def merge(options: dict, injected: dict) -> dict:
    """The fault options' BoardConfig keywords together with those of ``--inject`` names
    (rfv.sil.injections): lists of events and windows are joined, a VN-100 fault set of an
    injection adds its windows to the options'; any other keyword comes from the injection."""
    out = dict(options)
    for key, value in injected.items():
        if key == "resets":
            out["resets"] = sorted([*out.get("resets", []), *value],
                                   key=lambda r: r if isinstance(r, (int, float)) else r[0])
        elif key == "vn_faults" and "vn_faults" in out:
            mine = out["vn_faults"]
            mine.silent_windows = [*mine.silent_windows, *value.silent_windows]
            mine.crc_error_windows = [*mine.crc_error_windows, *value.crc_error_windows]
            mine.crc_error_probability = max(mine.crc_error_probability, value.crc_error_probability)
        else:
            out[key] = value
    return out
