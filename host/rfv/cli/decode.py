"""`rfv decode INPUT -o OUT.csv|.npz|.mat`: a raw capture (bytes as they came off the
laptop's serial port, transparent or XBee API) -> the telemetry table in SI units and radians.

Prints frames decoded, CRC failures, sequence gaps (frames lost) and bytes discarded.
Input with no valid frame at all (empty, random bytes, a truncated frame) is an error.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from rfv.cli._paths import add_overwrite, atomic_output, output_file
from rfv.errors import RfvError

#: no linear algebra here: one OpenBLAS thread (rfv.cli._one_blas_thread)
BLAS_THREADS = 1

MODES = ("auto", "plain", "api", "api_escaped", "api_unescaped")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "decode", help="decode a raw capture into a telemetry table (.csv, .npz, .mat)",
        description="Decode a raw capture (bytes as they came off the laptop's serial port: "
                    "transparent or XBee API, detected) into the telemetry table in SI units and "
                    "radians (angles and board time unwrapped). Prints frames decoded, CRC "
                    "failures, sequence gaps and bytes discarded.")
    p.add_argument("input", metavar="INPUT", help="raw byte file from the radio's serial port")
    p.add_argument("-o", "--output", metavar="OUT", required=True,
                   help="output table: .csv, .npz (numpy) or .mat (MATLAB)")
    p.add_argument("--mode", choices=MODES, default="auto",
                   help="input form (default: detected: plain byte stream or XBee API frames)")
    add_overwrite(p)
    p.set_defaults(func=run)


def _read_input(path: Path) -> bytes:
    if not path.exists():
        raise RfvError(f"{path}: no such file")
    if path.is_dir():
        raise RfvError(f"{path}: is a directory, not a capture file")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RfvError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not data:
        raise RfvError(f"{path}: is empty (0 bytes)")
    return data


def run(args) -> int:
    import sys

    from rfv.protocol import bulk
    from rfv.protocol.generated import TELEMETRY_ID
    from rfv.protocol.table import check_path, write_table

    src = Path(args.input)
    check_path(args.output)
    out = output_file(args.output, overwrite=args.overwrite, inputs=[src])
    data = _read_input(src)
    result = bulk.decode_bytes(data, mode=args.mode)
    if result.frames == 0:
        raise RfvError(
            f"{src}: no valid RFV frame in {len(data)} bytes ({result.crc_failures} CRC failures, "
            f"{result.bytes_discarded} bytes discarded): not a capture, or truncated")
    single = len(result.telemetry) if not result.batch_frames else \
        sum(1 for i in result.ids.tolist() if i == TELEMETRY_ID)
    counts = Counter({"Telemetry": single, "TelemetryBatch": result.batch_frames,
                      "Status": len(result.status)})
    counts.update(o["name"] for o in result.other)
    kinds = ", ".join(f"{n} {k}" for k, n in counts.items() if n)
    form = "XBee API frames" if result.mode == "api" else "plain byte stream"
    print(f"{src}: {len(data)} bytes, {form}")
    print(f"frames decoded: {result.frames} ({kinds})")
    print(f"CRC failures: {result.crc_failures}")
    print(f"sequence gaps: {result.seq_gaps} frames lost")
    print(f"board restarts: {result.restarts}" + (" (table column boot numbers the segments)" if result.restarts else ""))
    print(f"bytes discarded: {result.bytes_discarded}")
    print(f"telemetry samples: {len(result.telemetry)}, {result.samples_lost} lost"
          + (f", {result.unresolved_gaps} gaps unresolved" if result.unresolved_gaps else ""))
    if result.unresolved_gaps:
        print(f"warning: {src}: {result.unresolved_gaps} gaps whose length the frames cannot tell "
              "(no host clock in a raw stream; table column unresolved = 1, lost = -1; the board "
              "time after them may be off by multiples of 6.5536 s)", file=sys.stderr)
    with atomic_output(out) as tmp:
        write_table(tmp, result.telemetry)
    print(f"wrote {out} ({len(result.telemetry)} rows, {len(result.telemetry.dtype.names)} columns)")
    return 0
