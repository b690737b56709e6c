"""`rfv replay`: play a capture through the live plots, or its raw bytes out of a port."""

from __future__ import annotations

import argparse

from rfv.transport import DEFAULT_BAUD, baud_rate

#: no linear algebra here: one OpenBLAS thread (rfv.cli._one_blas_thread)
BLAS_THREADS = 1

HELP = "play a capture back: through the live plots, or raw bytes to a serial port"


def speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"speed must be a number, not {text!r}")
    if value < 0:
        raise argparse.ArgumentTypeError("speed must be >= 0 (0: as fast as possible)")
    return value


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "replay", help=HELP,
        description=HELP + ". Without --to-port the received bytes go through the same "
        "decoder and window as `rfv live`; with --to-port they are written to the port at "
        "their original receive times (scaled by 1/speed), so a host tool or a HIL test on "
        "the other end sees the recorded link.")
    p.add_argument("capture", metavar="FILE.mcap")
    p.add_argument("--speed", type=speed, default=1.0, metavar="X",
                   help="playback speed factor (default 1; 0: as fast as possible)")
    p.add_argument("--to-port", metavar="PORT", help="write the raw bytes to this port/URL")
    p.add_argument("--baud", type=baud_rate, default=DEFAULT_BAUD, metavar="B",
                   help=f"baud rate for --to-port (default {DEFAULT_BAUD})")
    p.add_argument("--window", type=float, default=10.0, metavar="S",
                   help="plot window length in seconds (default 10)")
    p.add_argument("--exit-at-end", action="store_true",
                   help="close the window when the capture ends")
    p.add_argument("--screenshot", metavar="PNG", help="save the window as PNG when it closes")
    p.set_defaults(func=run)


def run(args) -> int:
    from rfv.cli._capture import damage_status, open_capture
    from rfv.capture.replay import ReplaySource, replay_to_port

    cap = open_capture(args.capture, "replay")
    if args.to_port:
        from rfv.transport import open_port

        port = open_port(args.to_port, args.baud)
        try:
            written, took = replay_to_port(cap.raw, port, args.speed)
        finally:
            port.close()
        print(f"wrote {written} bytes ({len(cap.raw.t_ns_list)} reads, {cap.duration_s:.2f} s "
              f"recorded) to {args.to_port} in {took:.2f} s")
        return damage_status(cap)
    from rfv.live.qt_check import check_qt

    check_qt("rfv replay (without --to-port)")
    from rfv.capture import topics
    from rfv.live import run_live

    sent = [(log_ns, data) for log_ns, _, data in cap.messages.get(topics.SENT, [])]
    window = run_live(ReplaySource(cap.raw, args.speed, sent), window_s=args.window,
                      title=f"rfv replay {args.capture}", close_at_end=args.exit_at_end,
                      screenshot=args.screenshot)
    d = window.decoder
    print(f"replayed {window.bytes_received} bytes: {d.frames} frames, {d.crc_failures} CRC "
          f"failures, {d.seq_gaps} frames lost")
    return damage_status(cap)
