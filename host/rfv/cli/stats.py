"""`rfv stats`: duration, frames, rate, gaps, CRC failures, jitter and INS staleness of a capture."""

from __future__ import annotations

import json

HELP = "print link and timing statistics of a capture"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "stats", help=HELP,
        description=HELP + ". Decodes the raw bytes again. Period and jitter use the board "
        "clock (t_board) over consecutive frames; jitter is |period - median period|. Exit "
        "status 1: the capture is damaged; the figures cover everything intact, each damaged "
        "stretch is listed on stderr and its samples are counted apart from radio loss.")
    p.add_argument("capture", metavar="FILE.mcap")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from rfv.cli._capture import damage_status, open_capture
    from rfv.capture.analysis import capture_stats, decode_capture, format_stats

    cap = open_capture(args.capture, "stats")
    stats = capture_stats(cap, decode_capture(cap))
    print(json.dumps(stats, indent=1) if args.json else format_stats(stats))
    return damage_status(cap)
