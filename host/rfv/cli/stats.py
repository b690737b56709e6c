"""`rfv stats`: duration, frames, rate, gaps, CRC failures, jitter and INS staleness of a capture."""

from __future__ import annotations

import json

#: no linear algebra here: one OpenBLAS thread (rfv.cli._one_blas_thread)
BLAS_THREADS = 1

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
    p.add_argument("--radio", default=None, metavar="PROFILE",
                   help="radio profile the link utilisation is computed for (rfv.sil.air: 802.15.4, zigbee, "
                        "...; 'ideal' leaves it out; default: the profile the firmware's default configuration "
                        "is built for, 802.15.4)")
    p.set_defaults(func=run)


def run(args) -> int:
    from rfv.cli._capture import damage_status, open_capture
    from rfv.capture.analysis import capture_stats, decode_capture, format_stats

    from rfv.capture.link import format_link, link_figures
    from rfv.errors import RfvError
    from rfv.protocol import batch
    from rfv.sil import air

    if args.radio is None:
        args.radio = air.DEFAULT_RADIO
    if args.radio != air.IDEAL and args.radio not in air.PROFILES:
        raise RfvError(f"unknown radio profile {args.radio!r} (one of {', '.join(air.PROFILE_NAMES)})")
    cap = open_capture(args.capture, "stats")
    res = decode_capture(cap)
    stats = capture_stats(cap, res)
    air_time = None
    if args.radio != air.IDEAL:
        prof = air.profile(args.radio)
        air_time = lambda n: prof.air_time(n, prof.mean_backoff_units)  # noqa: E731
    lay = batch.layout("TelemetryBatch")
    period = lay.time_step * lay.fields[lay.time_index].scale  # the sample period [s]
    stats["link"] = link_figures(res, bytes(cap.raw.data), period, cap.duration_s, air_time, args.radio)
    text = format_stats(stats)
    extra = format_link(stats["link"])
    print(json.dumps(stats, indent=1) if args.json else "\n".join([text, *extra]))
    return damage_status(cap)
