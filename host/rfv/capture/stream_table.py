"""Telemetry tables built frame batch by frame batch, unwrapped exactly like the bulk decoder.

rfv.protocol.table.telemetry_table unwraps the wire values of one run of frames. A live
stream arrives in pieces, so `TelemetryAccumulator` carries the last frame's wire and
unwrapped values from one batch to the next (using the protocol's own `unwrap_counts`) and
hands telemetry_table integer columns that are already continuous; telemetry_table's unwrap
leaves them unchanged, so the rows equal those of decoding the whole stream at once.
"""

from __future__ import annotations

import numpy as np

from rfv.protocol import generated as g
from rfv.protocol.table import (TELEMETRY_DTYPE, frame_rows, last_batch_index, restart_rows,
                                telemetry_table, unwrap_counts)
from rfv.protocol.timeline import Timeline

_TEL = g.MESSAGES["Telemetry"]
_WRAP = [(f.name, f.span, f.unwrap) for f in _TEL.fields if f.wrap]
_FLAGS = next(f.name for f in _TEL.fields if f.bits == "TelemetryFlags")


class TelemetryAccumulator:
    """feed(frames[, t_host_s]) -> table rows (rfv.protocol.table.TELEMETRY_DTYPE) of their
    telemetry rows (Telemetry frames, and every sample of TelemetryBatch frames), continuous with
    every earlier call: the angles' unwrap and the timeline (board time, seq, index, losses:
    rfv.protocol.timeline) carry over, so the rows equal those of tabling the whole stream at once.
    `t_host_s`: host receive time of these frames [s] (resolves gaps in Telemetry frames). A board
    restart (rfv.protocol.table.restart_rows: a row flagged streaming_restarted, not the stream's
    first, or a batch row whose sample index is behind the previous batch row's, in this call or
    an earlier one) starts a new boot segment: `boot` counts up and the unwrap starts afresh
    there, as in telemetry_table. So any split of the stream gives the same rows."""

    def __init__(self) -> None:
        self._last: dict[str, tuple[int, int]] | None = None  # angle name -> (wire, unwrapped)
        self._boot = 0  # boot segment of the last row
        self._last_index: int | None = None  # sample index of the last batch row (restart_rows)
        self._timeline = Timeline()

    def feed(self, frames, t_host_s: float | None = None) -> np.ndarray:
        return self.feed_rows(frame_rows(frames, None if t_host_s is None else [t_host_s] * len(frames)))

    def feed_rows(self, a: dict, t_host_s: float | None = None) -> np.ndarray:
        """feed() from the rows' wire values in rfv.protocol.table.frame_rows' form (raw, seq,
        wide, index, decimation, first, t_host: what rfv.protocol.block.BlockDecoder gives);
        `t_host_s`, if given, is the host time of every row (else a["t_host"])."""
        raw = a["raw"]
        n = len(a["seq"])
        if not n:
            return np.zeros(0, dtype=TELEMETRY_DTYPE)
        # the same restarts as telemetry_table's boot segments (flag, or the index went back
        # from the previous batch row's, also across calls); the stream's first row starts boot 0
        index = np.asarray(a["index"], dtype=np.int64)
        restart = restart_rows(raw[_FLAGS], index, self._last_index)
        if self._last is None:
            restart[0] = 0
        starts = np.flatnonzero(restart).tolist()
        values = dict(raw)
        last = self._last or {}
        new_last = {}
        for name, span, mode in _WRAP:
            if name == "t_board":
                continue
            col = values[name]
            out = np.empty(len(col), dtype=np.int64)
            for k, (lo, hi) in enumerate(zip([0, *starts], [*starts, len(col)])):
                if hi <= lo:
                    continue
                piece = col[lo:hi]
                if k == 0 and name in last:  # continues the previous call's segment
                    wire, unwrapped = last[name]
                    out[lo:hi] = unwrap_counts(np.concatenate(([wire], piece)), span, mode)[1:] + (
                        unwrapped - wire)
                else:
                    out[lo:hi] = unwrap_counts(piece, span, mode)
            new_last[name] = (int(col[-1]), int(out[-1]))
            values[name] = out
        first_call = self._last is None
        self._last = new_last
        last_index, self._last_index = self._last_index, last_batch_index(index, self._last_index)
        t_host = a.get("t_host")
        if t_host_s is not None:
            t_host = np.full(n, t_host_s)
        table = telemetry_table(values, a["seq"], wide=a["wide"], index=a["index"],
                                decimation=a["decimation"], first=a["first"], t_host=t_host,
                                timeline=self._timeline, boot0=self._boot, continues=not first_call,
                                last_index=last_index, unwrapped=True)
        self._boot = int(table["boot"][-1])
        return table
