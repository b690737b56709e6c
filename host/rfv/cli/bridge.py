"""`rfv bridge`: serve a telemetry link live to Foxglove (WebSocket), without a window."""

from __future__ import annotations

import signal
import sys
import time

from rfv.errors import RfvError
from rfv.transport import DEFAULT_BAUD, ReconnectingPort, baud_rate

HELP = "serve a telemetry link live to Foxglove over WebSocket (no window; optionally record)"


def register(subparsers) -> None:
    from rfv.cli.record import positive_seconds
    from rfv.live.foxglove_server import DEFAULT_HOST, DEFAULT_PORT

    p = subparsers.add_parser(
        "bridge", help=HELP,
        description=HELP + ". Foxglove (Open connection -> Foxglove WebSocket, ws://HOST:PORT) sees "
        "/rfv/telemetry, /rfv/status, /rfv/ack, /rfv/config and /rfv/link with the JSON schemas of "
        "an rfv capture, so the layouts made for recordings work live. The first line printed is "
        "the server's address.")
    p.add_argument("--port", required=True, help="device or pyserial URL of the link")
    p.add_argument("--baud", type=baud_rate, default=DEFAULT_BAUD, metavar="B",
                   help=f"baud rate (default {DEFAULT_BAUD})")
    p.add_argument("--listen", metavar="HOST:PORT", default=f"{DEFAULT_HOST}:{DEFAULT_PORT}",
                   help=f"where the WebSocket server listens (default {DEFAULT_HOST}:{DEFAULT_PORT}: "
                        "this machine only; 0.0.0.0:PORT serves the network, without authentication; "
                        "port 0: any free port)")
    p.add_argument("--record", metavar="FILE.mcap", help="also record the link to this capture")
    p.add_argument("--overwrite", action="store_true", help="replace the --record file")
    p.add_argument("--duration", type=positive_seconds, metavar="S",
                   help="stop after S seconds (default: until Ctrl-C)")
    p.set_defaults(func=run)


class _Stop(Exception):
    pass


def run(args) -> int:
    from rfv.live.foxglove_server import FoxgloveSink, Fanout, listen_address
    from rfv.protocol.stream import StreamDecoder

    if args.record and not args.record.endswith(".mcap"):
        raise RfvError(f"--record {args.record} must end in .mcap")
    host, number = listen_address(args.listen)
    fox = FoxgloveSink(host, number)
    writer = None
    pending: list = []

    def on_event(event):
        (pending.append if sink is None else sink.write_event)(event)

    sink = None
    try:
        port = ReconnectingPort(args.port, args.baud, on_event=on_event)
    except BaseException:
        fox.close()
        raise
    try:
        if args.record:
            from rfv.capture import CaptureWriter
            writer = CaptureWriter(args.record, overwrite=args.overwrite,
                                   metadata={"port": args.port, "baud": args.baud})
        sink = Fanout(writer, fox) if writer is not None else fox
        for event in pending:
            sink.write_event(event)
        print(f"{fox.url}", flush=True)
        print(f"rfv bridge: serving {args.port} @ {args.baud} to Foxglove on {fox.url}",
              file=sys.stderr, flush=True)
        decoder = StreamDecoder()

        def on_term(signum, frame):
            raise _Stop()
        old_term = signal.signal(signal.SIGTERM, on_term)
        start = time.monotonic()
        try:
            while args.duration is None or time.monotonic() - start < args.duration:
                data = port.read()
                if data:
                    t_ns = port.receive_ns
                    sink.write_raw(t_ns, data)
                    frames = decoder.feed(data)
                    if frames:
                        sink.write_frames(t_ns, frames)
                else:
                    sink.maybe_flush()
        except (KeyboardInterrupt, _Stop):
            pass
        finally:
            signal.signal(signal.SIGTERM, old_term)
    finally:
        port.close()
        fox.close()
        if writer is not None:
            writer.close()
    print(f"rfv bridge: {port.bytes_received} bytes, {decoder.frames} frames, {decoder.crc_failures} "
          f"CRC failures, {decoder.seq_gaps} frames lost; {fox.messages} messages served"
          + (f" -> {args.record}" if args.record else ""), file=sys.stderr)
    return 0
