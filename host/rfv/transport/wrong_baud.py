"""The wrong-baud-rate diagnosis shared by `rfv record`, `rfv live` and the capture tools.

A link at the wrong baud rate delivers bytes but never a frame with a valid CRC. This module
holds the threshold and the message only (no Qt, no serial port), so a headless recorder
and the live window say the same thing.
"""

from __future__ import annotations

#: Bytes without a single valid frame after which the link is reported as a wrong baud rate.
WRONG_BAUD_BYTES = 4096

#: Rates tried first when the configured one gives no frames [bit/s], most likely first.
COMMON_BAUDS = (230400, 115200, 460800, 921600, 57600)


def wrong_baud_message(nbytes: int, baud: int | None) -> str:
    """One line: no valid frame in `nbytes` bytes, and three other rates to try."""
    others = [b for b in COMMON_BAUDS if b != baud]
    return (f"no valid frames in {nbytes} bytes: wrong baud rate? try --baud "
            + " or --baud ".join(str(b) for b in others[:3]))
