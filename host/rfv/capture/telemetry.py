"""The telemetry table of a capture file: MCAP (rfv record) or raw bytes (what rfv decode reads),
for the commands that analyse a capture as a whole (rfv validate, rfv identify)."""

from __future__ import annotations

from pathlib import Path

from rfv.errors import RfvError

MCAP_MAGIC = b"\x89MCAP0\r\n"


def load_telemetry(path: str | Path):
    """Telemetry table (rfv.protocol.table.TELEMETRY_COLUMNS) and the decode result of an MCAP
    capture (host/rfv/capture) or a raw byte file (as `rfv decode` reads)."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            head = f.read(len(MCAP_MAGIC))
    except IsADirectoryError:
        raise RfvError(f"{path}: is a directory, not a capture") from None
    except OSError as exc:
        raise RfvError(f"cannot read {path}: {exc.strerror or exc}") from None
    if head == MCAP_MAGIC:
        from rfv.capture.analysis import decode_capture
        from rfv.capture.reader import read_capture

        res = decode_capture(read_capture(str(path)))
    else:
        from rfv.protocol.bulk import decode_bytes

        res = decode_bytes(path.read_bytes())
    if len(res.telemetry) < 50:
        raise RfvError(f"{path}: only {len(res.telemetry)} telemetry samples decoded; need at least 50")
    return res.telemetry, res
