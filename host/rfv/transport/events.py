"""Link events: what happened to the serial link, with host timestamps."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass

#: Event kinds, in the order a recording meets them.
KINDS = ("opened", "lost", "reopened", "closed")


@dataclass(frozen=True)
class LinkEvent:
    """One change of the link state.

    kind:   "opened" (first open), "lost" (read failed: unplugged, pty closed, socket dropped),
            "reopened" (port is back after a loss), "closed" (end of the recording),
            "board" (the board heard after a gap is not the one before it, or it restarted;
            rfv.capture.continuity).
    t_ns:   host time of the event, nanoseconds since the Unix epoch (time.time_ns).
    port:   the port path or URL.
    detail: one line: the error that ended the link, or the settings it was opened with.
    gap_s:  for "reopened": seconds between "lost" and "reopened" (no bytes could arrive).
    """

    kind: str
    t_ns: int
    port: str
    detail: str = ""
    gap_s: float | None = None

    def to_json(self) -> bytes:
        return json.dumps(asdict(self), separators=(",", ":")).encode()

    @classmethod
    def from_json(cls, data: bytes) -> "LinkEvent":
        d = json.loads(data)
        return cls(kind=d["kind"], t_ns=int(d["t_ns"]), port=d["port"],
                   detail=d.get("detail", ""), gap_s=d.get("gap_s"))
