"""`rfv live`: plot a telemetry link as it arrives (and optionally record it)."""

from __future__ import annotations

import os
import sys

from rfv.errors import RfvError
from rfv.transport import DEFAULT_BAUD, ReconnectingPort, baud_rate

HELP = "live plots of a telemetry link (sigma, alpha, wheel angles, rates, link health)"


def require_display() -> None:
    """RfvError unless Qt can open a window here (a display, or QT_QPA_PLATFORM set)."""
    if os.environ.get("QT_QPA_PLATFORM") or sys.platform in ("win32", "darwin"):
        return
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RfvError("no display to open a window on (set DISPLAY, or QT_QPA_PLATFORM="
                       "offscreen with --duration/--screenshot; `rfv record` needs no display)")


def register(subparsers) -> None:
    from rfv.cli.record import positive_seconds

    p = subparsers.add_parser(
        "live", help=HELP,
        description=HELP + ". Space pauses; drag/wheel zooms (pyqtgraph); the crosshair "
        "shows every curve's value; the window length is in the toolbar.")
    p.add_argument("--port", required=True, help="device or pyserial URL")
    p.add_argument("--baud", type=baud_rate, default=DEFAULT_BAUD, metavar="B",
                   help=f"baud rate (default {DEFAULT_BAUD})")
    p.add_argument("--window", type=positive_seconds, default=10.0, metavar="S",
                   help="rolling window length in seconds (default 10)")
    p.add_argument("--record", metavar="FILE.mcap", help="record to this capture while plotting")
    p.add_argument("--overwrite", action="store_true", help="replace the --record file")
    p.add_argument("--duration", type=positive_seconds, metavar="S",
                   help="close the window after S seconds")
    p.add_argument("--screenshot", metavar="PNG", help="save the window as PNG when it closes")
    p.add_argument("--radio", default="802.15.4", metavar="PROFILE",
                   help="radio profile for the link's air share (rfv.sil.air: 802.15.4, zigbee, ...; "
                        "'ideal' leaves it out; default 802.15.4)")
    p.set_defaults(func=run)


def run(args) -> int:
    from rfv.capture import CaptureWriter
    from rfv.live import run_live

    from rfv.sil import air

    require_display()
    if args.radio != air.IDEAL and args.radio not in air.PROFILES:
        raise RfvError(f"unknown radio profile {args.radio!r} (one of {', '.join(air.PROFILE_NAMES)})")
    air_time = None
    if args.radio != air.IDEAL:
        prof = air.profile(args.radio)
        air_time = lambda n: prof.air_time(int(round(n)), prof.mean_backoff_units)  # noqa: E731
    if args.record and not args.record.endswith(".mcap"):
        raise RfvError(f"--record {args.record} must end in .mcap")
    writer = None
    pending: list = []

    def on_event(event):
        (pending.append if writer is None else writer.write_event)(event)

    port = ReconnectingPort(args.port, args.baud, on_event=on_event)
    try:
        if args.record:
            writer = CaptureWriter(args.record, overwrite=args.overwrite,
                                   metadata={"port": args.port, "baud": args.baud})
            for event in pending:
                writer.write_event(event)
        window = run_live(port, window_s=args.window, recorder=writer,
                          title=f"rfv live {args.port} @ {args.baud}",
                          duration=args.duration, screenshot=args.screenshot, air_time=air_time,
                          radio=args.radio)
    finally:
        port.close()
        if writer is not None:
            writer.close()
    d = window.decoder
    print(f"{window.bytes_received} bytes: {d.frames} frames, {d.crc_failures} CRC failures, "
          f"{d.seq_gaps} frames lost" + (f" -> {args.record}" if args.record else ""))
    return 0

