"""`rfv record`: keep every byte of a telemetry link in a crash-safe MCAP capture."""

from __future__ import annotations

import signal
import sys
import time

from rfv.errors import RfvError
from rfv.transport import DEFAULT_BAUD, ReconnectingPort, baud_rate

#: no linear algebra here: one OpenBLAS thread (rfv.cli._one_blas_thread)
BLAS_THREADS = 1

HELP = "record a serial link to an MCAP capture (raw bytes + decoded samples)"


def positive_seconds(text: str) -> float:
    import argparse
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, not {text!r}")
    if not value > 0:
        raise argparse.ArgumentTypeError(f"duration must be > 0 s, not {text}")
    return value


def register(subparsers) -> None:
    p = subparsers.add_parser("record", help=HELP, description=HELP + ". Ctrl-C or SIGTERM "
                              "stops and closes the file; a killed recording loses at most the "
                              "last 0.5 s. An unplugged port is reopened when it comes back.")
    p.add_argument("--port", required=True, help="device or pyserial URL (/dev/ttyUSB0, "
                   "/dev/pts/3, socket://host:port, loop://)")
    p.add_argument("-o", "--output", required=True, metavar="FILE.mcap", help="capture to write")
    p.add_argument("--duration", type=positive_seconds, metavar="S",
                   help="stop after S seconds (default: until Ctrl-C)")
    p.add_argument("--baud", type=baud_rate, default=DEFAULT_BAUD, metavar="B",
                   help=f"baud rate (default {DEFAULT_BAUD})")
    p.add_argument("--overwrite", action="store_true", help="replace FILE if it exists")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=run)


def run(args) -> int:
    from rfv.capture import CaptureWriter
    from rfv.capture.continuity import BoardContinuity
    from rfv.transport.events import LinkEvent
    from rfv.transport.wrong_baud import WRONG_BAUD_BYTES, wrong_baud_message
    from rfv.protocol.stream import StreamDecoder

    if not args.output.endswith(".mcap"):
        raise RfvError(f"output {args.output} must end in .mcap")
    pending: list = []
    writer = None
    continuity = BoardContinuity()

    def on_event(event):
        if writer is None:
            pending.append(event)
        else:
            writer.write_event(event)
        if event.kind == "lost":
            print(f"rfv record: link lost on {event.port}: {event.detail}; waiting for it to "
                  "come back", file=sys.stderr)
        elif event.kind == "reopened":
            continuity.reopened()
            print(f"rfv record: link back on {event.port} after {event.gap_s:.2f} s",
                  file=sys.stderr)

    port = ReconnectingPort(args.port, args.baud, on_event=on_event)
    try:
        writer = CaptureWriter(args.output, overwrite=args.overwrite,
                               metadata={"port": args.port, "baud": args.baud})
    except BaseException:
        port.close()
        raise
    for event in pending:
        writer.write_event(event)

    # SIGTERM and Ctrl-C end the loop after the read in progress has been recorded and
    # decoded (an exception raised from the handler could land between the two)
    signalled: list[int] = []

    def on_signal(signum, frame):
        signalled.append(signum)
    old_term = signal.signal(signal.SIGTERM, on_signal)
    old_int = signal.signal(signal.SIGINT, on_signal)
    decoder = StreamDecoder()

    def decoded(t_ns: int, frames) -> int:
        """Writes decoded frames and marks a board change; returns 1 if there was one."""
        writer.write_frames(t_ns, frames)
        note = continuity.frames(t_ns, frames)
        if not note:
            return 0
        writer.write_event(LinkEvent("board", t_ns, args.port, note))
        print(f"rfv record: warning: {note} (marked in the capture)", file=sys.stderr)
        return 1

    last_ns = time.time_ns()
    start = time.monotonic()
    last_line = start
    warned = False
    stopped_by = "duration"
    board_changes = 0
    show = sys.stderr.isatty() and not args.quiet
    try:
        try:
            while (args.duration is None or time.monotonic() - start < args.duration) and not signalled:
                # the last read waits only until the end of the duration, not a whole timeout
                data = port.read(wait=None if args.duration is None
                                 else start + args.duration - time.monotonic())
                if data:
                    t_ns = last_ns = port.receive_ns
                    writer.write_raw(t_ns, data)
                    board_changes += decoded(t_ns, decoder.feed(data))
                    if (not warned and decoder.frames == 0
                            and port.bytes_received >= WRONG_BAUD_BYTES):
                        warned = True
                        print(f"rfv record: warning: {wrong_baud_message(port.bytes_received, args.baud)}"
                              " (still recording the raw bytes)", file=sys.stderr)
                else:
                    writer.maybe_flush()
                now = time.monotonic()
                if show and now - last_line >= 1.0:
                    last_line = now
                    print(f"\r{now - start:7.1f} s  {port.bytes_received} bytes  "
                          f"{decoder.frames} frames  {decoder.crc_failures} CRC failures  "
                          f"{decoder.seq_gaps} lost", end="", file=sys.stderr)
        except KeyboardInterrupt:
            stopped_by = "signal"
        if signalled:
            stopped_by = "signal"
        port.close()
        # End of input: frames still held by the decoder (a recording shorter than its mode
        # detection window, a last frame whose end the port delivered) go to the JSON channels too.
        board_changes += decoded(last_ns, decoder.finish())
        writer.close()
    except RfvError:
        port.close()
        raise
    finally:
        signal.signal(signal.SIGTERM, old_term)
        signal.signal(signal.SIGINT, old_int)
        if show:
            print(file=sys.stderr)
    elapsed = time.monotonic() - start
    gaps = sum(1 for e in port.events if e.kind == "lost")
    print(f"recorded {elapsed:.1f} s from {args.port}: {port.bytes_received} bytes, "
          f"{decoder.frames} frames ({decoder.frames / elapsed if elapsed else 0:.1f}/s), "
          f"{decoder.crc_failures} CRC failures, {decoder.seq_gaps} frames lost, "
          f"{gaps} link gaps" + (f", {board_changes} board changes" if board_changes else "")
          + f" -> {args.output}"
          + (" (stopped)" if stopped_by == "signal" else ""))
    return 0
