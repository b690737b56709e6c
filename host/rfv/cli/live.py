"""`rfv live`: plot a telemetry link as it arrives (and optionally record it)."""

from __future__ import annotations

from rfv.errors import RfvError
from rfv.transport import DEFAULT_BAUD, ReconnectingPort, baud_rate

HELP = "live plots of a telemetry link (sigma, alpha, wheel angles, rates, link health)"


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
    p.set_defaults(func=run)


def run(args) -> int:
    from rfv.live.qt_check import check_qt

    if args.record and not args.record.endswith(".mcap"):
        raise RfvError(f"--record {args.record} must end in .mcap")
    check_qt("rfv live")  # before the port is opened: a missing library is one line
    from rfv.capture import CaptureWriter
    from rfv.live import run_live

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
                          duration=args.duration, screenshot=args.screenshot)
    finally:
        port.close()
        if writer is not None:
            writer.close()
    d = window.decoder
    print(f"{window.bytes_received} bytes: {d.frames} frames, {d.crc_failures} CRC failures, "
          f"{d.seq_gaps} frames lost" + (f" -> {args.record}" if args.record else ""))
    return 0

