"""The telemetry table: columns, the one place where wrap fields and counters are unwrapped,
and the writers for .csv, .npz and .mat (used by `rfv decode` and `rfv export`).

Both decoders (stream.py frame by frame, bulk.py vectorised) build their table with
`telemetry_table`, so they unwrap identically (tests/protocol/test_table.py proves the two
tables equal). One row per telemetry sample: a Telemetry frame gives one, a TelemetryBatch
frame one per sample it carries. Unwrapping works on the integer wire values, exactly:
    angles (unwrap "nearest"): each step between received rows taken in [-span/2, span/2)
    t_board, seq, index, lost, unresolved: rfv.protocol.timeline (wide counters of batches;
        for Telemetry frames the host receive clock where known and the seq check; a gap that
        cannot be resolved is flagged in `unresolved`, its `lost` is -1)
and the physical value is then unwrapped_raw * scale.

Board restarts (stream.py's rules: a row flagged streaming_restarted other than the first, or a
batch row whose sample index is behind the previous batch row's) start
a new boot segment: column `boot` numbers them (0, 1, ...), and every unwrapped column (seq,
t_board, the angles) is unwrapped within its segment, from the segment's first wire value (the
board's clock, sequence and encoder counters restart at boot).
"""

from __future__ import annotations

import csv
import itertools
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from rfv.errors import RfvError
from rfv.protocol import generated as g
from rfv.protocol.columns import (BASE_COLUMNS, FLAG_COLUMNS, FLAG_FIELD, TELEMETRY_COLUMNS,  # noqa: F401
                                  TIMELINE_COLUMNS, TIMELINE_DEFAULTS, UNITS, column_dtype)
from rfv.protocol.stream import index_went_back
from rfv.protocol.timeline import Rows, Timeline

_TEL = g.MESSAGES["Telemetry"]
_FIELDS = {f.name: f for f in _TEL.fields}
_FLAG_FIELD = FLAG_FIELD
_TIME = next(f for f in _TEL.fields if f.name == "t_board")
_RESTART_BIT = g.BITS[_FLAG_FIELD.bits]["streaming_restarted"]

TELEMETRY_DTYPE = np.dtype([(c, column_dtype(c)) for c in TELEMETRY_COLUMNS], align=True)


def restart_rows(flags: np.ndarray, index: np.ndarray | None = None,
                 last_index: int | None = None) -> np.ndarray:
    """1 where a telemetry row restarts the board (module doc), else 0 (int64): flagged
    streaming_restarted, or a batch row (`index` >= 0) whose sample index went back from the
    previous batch row's (rfv.protocol.stream.index_went_back). `last_index`: the sample index of
    the last batch row before these rows (a stream tabled piece by piece), None if there is none.
    Row 0 is reported as it is; the stream's first row starting boot 0 is the caller's rule."""
    restart = (np.asarray(flags).astype(np.int64) >> _RESTART_BIT) & 1
    if index is not None and restart.size:
        index = np.asarray(index, dtype=np.int64)
        at = np.flatnonzero(index >= 0)
        prev = index[at] if last_index is None else np.concatenate(([last_index], index[at]))
        rows = at[1:] if last_index is None else at
        if prev.size > 1:
            restart[rows[index_went_back(prev[:-1], prev[1:])]] = 1
    return restart


def last_batch_index(index: np.ndarray | None, last_index: int | None = None) -> int | None:
    """The sample index of the last batch row (`index` >= 0) among these rows, else `last_index`
    (what restart_rows needs as `last_index` for the rows that follow)."""
    if index is not None:
        at = np.flatnonzero(np.asarray(index) >= 0)
        if at.size:
            return int(index[at[-1]])
    return last_index


def boot_index(flags: np.ndarray, index: np.ndarray | None = None, last_index: int | None = None,
               continues: bool = False) -> np.ndarray:
    """Boot segment (0, 1, ...) of each telemetry row from restart_rows (module doc), counted
    from 0. `continues`: the rows continue an earlier piece (whose last batch row's index is
    `last_index`), so row 0 starts a new segment (boot 1) if it restarts; otherwise row 0 is the
    stream's first row and starts boot 0."""
    restart = restart_rows(flags, index, last_index if continues else None)
    if restart.size and not continues:
        restart[0] = 0
    return np.cumsum(restart)


FORMATS = (".csv", ".npz", ".mat")


_WRAP_TYPES = {1 << 8: (np.int8, np.uint8), 1 << 16: (np.int16, np.uint16),
               1 << 32: (np.int32, np.uint32)}


def unwrap_counts(raw: np.ndarray, span: int, mode: str) -> np.ndarray:
    """Unwrap integer wire values modulo `span`: mode "nearest", "forward" or "seq" (module doc).

    The step between consecutive values is reduced modulo span into [-span/2, span/2)
    (nearest), [0, span) (forward) or [1, span] (seq), then summed from the first value."""
    raw = np.asarray(raw)
    if raw.size == 0:
        return raw.astype(np.int64)
    step = np.diff(raw.astype(np.int64))
    types = _WRAP_TYPES.get(span)
    if mode == "nearest":
        step = step.astype(types[0]).astype(np.int64) if types else (step + span // 2) % span - span // 2
    elif mode == "forward":
        step = step.astype(types[1]).astype(np.int64) if types else step % span
    elif mode == "seq":
        step = ((step - 1).astype(types[1]).astype(np.int64) if types else (step - 1) % span) + 1
    else:
        raise ValueError(f"unknown unwrap mode {mode!r}")
    out = np.empty(raw.size, dtype=np.int64)
    out[0] = raw[0]
    np.cumsum(step, out=out[1:])
    out[1:] += out[0]
    return out


_CHUNK = 4096  # rows at a time (~0.5 MB of table): the strided writes and the unwrapping stay in cache


class _Unwrap:
    """unwrap_counts applied chunk by chunk, carrying the last wire and unwrapped value, so
    the result equals unwrap_counts over the whole column."""

    def __init__(self, span: int, mode: str) -> None:
        self.span, self.mode = span, mode
        self.last: tuple[int, int] | None = None  # (wire, unwrapped)

    def __call__(self, chunk: np.ndarray, breaks: Sequence[int] = ()) -> np.ndarray:
        """``breaks``: positions in ``chunk`` where a new segment starts (unwrapped afresh)."""
        if len(breaks):
            out = np.empty(len(chunk), dtype=np.int64)
            lo = 0
            for b in [*breaks, len(chunk)]:
                if b > lo:
                    out[lo:b] = self(chunk[lo:b])
                if b < len(chunk):
                    self.last = None
                lo = b
            return out
        if self.last is None:
            out = unwrap_counts(chunk, self.span, self.mode)
        else:
            wire, unwrapped = self.last
            out = unwrap_counts(np.concatenate(([wire], chunk)), self.span, self.mode)[1:]
            out += unwrapped - wire
        self.last = (int(chunk[-1]), int(out[-1]))
        return out


def telemetry_table(raw: Mapping[str, np.ndarray], seq: np.ndarray, *, wide=None, index=None,
                    decimation=None, first=None, t_host=None, timeline: Timeline | None = None,
                    boot0: int = 0, continues: bool = False, last_index: int | None = None,
                    unwrapped: bool = False) -> np.ndarray:
    """The table from the wire values of consecutive telemetry rows (one array per Telemetry
    field; `seq` the seq of the frame carrying each row). Batch rows also give `wide` (32-bit
    board time), `index`, `decimation` and `first` (first row of its frame); -1 / 1 / True for
    Telemetry rows. `t_host`: host receive time per row [s] (NaN unknown). `timeline`, `boot0`,
    `continues`, `last_index`: carried state when a stream is tabled piece by piece
    (stream_table; `last_index` the sample index of the previous pieces' last batch row, so a
    restart at row 0 is found from the index going back as within a piece: boot_index);
    `unwrapped`: the wrap fields other than t_board are already unwrapped within each boot
    segment (stream_table does it across pieces), so they are taken as they are."""
    n = len(seq)
    table = np.empty(n, dtype=TELEMETRY_DTYPE)  # every column is written below
    neg = np.full(n, -1, dtype=np.int64)
    flags = np.asarray(raw[_FLAG_FIELD.name]).astype(np.uint8)
    # the first row continues the previous piece's segment unless it restarts (restart_rows)
    boot = boot_index(flags, index, last_index, continues)
    seg = np.zeros(n, dtype=bool)
    if n:
        seg[1:] = np.diff(boot) != 0
        seg[0] = (not continues) or bool(boot[0])
    boot = boot + boot0
    rows = Rows(t16=np.asarray(raw[_TIME.name]).astype(np.int64), seq8=np.asarray(seq).astype(np.int64),
                wide=neg if wide is None else np.asarray(wide, dtype=np.int64),
                index=neg if index is None else np.asarray(index, dtype=np.int64),
                decimation=np.ones(n, np.int64) if decimation is None else np.asarray(decimation, np.int64),
                first=np.ones(n, bool) if first is None else np.asarray(first, bool),
                t_host=None if t_host is None else np.asarray(t_host, dtype=np.float64),
                segment_start=seg)
    tl = timeline if timeline is not None else Timeline()
    res = tl.resolve(rows)
    table["index"] = res.index
    table["lost"] = res.lost
    table["unresolved"] = res.unresolved
    table["decimation"] = rows.decimation
    cols: list[tuple[str, np.ndarray, float | None, _Unwrap | None]] = [("seq", res.seq, None, None)]
    for f in _TEL.fields:
        if f is _TIME:
            cols.append((f.name, res.ticks, f.scale, None))
            continue
        cols.append((f.name, np.asarray(raw[f.name]), f.scale,
                     _Unwrap(f.span, f.unwrap) if f.wrap and not unwrapped else None))
    bits = list(g.BITS[_FLAG_FIELD.bits].items())
    table["boot"] = boot
    starts = np.flatnonzero(np.diff(boot)) + 1  # rows that start a boot segment (after row 0)
    for lo in range(0, n, _CHUNK):
        hi = min(n, lo + _CHUNK)
        part = table[lo:hi]
        breaks = (starts[(starts >= lo) & (starts < hi)] - lo).tolist() if starts.size else ()
        for name, col, scale, unwrap in cols:
            c = col[lo:hi] if unwrap is None else unwrap(col[lo:hi], breaks)
            if scale is None:
                part[name] = c
            else:  # int -> float64, then times the scale, written in place
                np.multiply(c, scale, out=part[name], dtype=np.float64)
        fl = flags[lo:hi]
        for name, bit in bits:
            part[name] = (fl >> bit) & 1
    return table


def frame_rows(frames: Sequence, t_host: Sequence[float] | None = None) -> dict:
    """telemetry_table's arguments (raw, seq, wide, index, decimation, first, t_host) for the
    telemetry rows of stream.Frame objects (Telemetry frames and batch frames, in order);
    t_host: one host time per frame, or None."""
    raw = {f.name: [] for f in _TEL.fields}
    seq, wide, index, dec, first, th = [], [], [], [], [], []
    for j, fr in enumerate(frames):
        if fr.msg_id == _TEL.id:
            for name in raw:
                raw[name].append(fr.raw[name])
            seq.append(fr.seq)
            wide.append(-1)
            index.append(-1)
            dec.append(1)
            first.append(True)
            n = 1
        elif getattr(fr, "batch", None) is not None:
            b = fr.batch
            n = b.count
            for name in raw:
                raw[name].extend(b.raw[name].tolist())
            seq += [fr.seq] * n
            wide += (b.time % (1 << 32)).tolist()
            index += (b.index % (1 << 32)).tolist()
            dec += [b.decimation] * n
            first += [True] + [False] * (n - 1)
        else:
            continue
        if t_host is not None:
            th += [t_host[j]] * n
    out = {"raw": {f.name: np.array(raw[f.name], dtype=np.float64 if f.type == "f32" else np.int64)
                   for f in _TEL.fields},
           "seq": np.array(seq, dtype=np.int64), "wide": np.array(wide, dtype=np.int64),
           "index": np.array(index, dtype=np.int64), "decimation": np.array(dec, dtype=np.int64),
           "first": np.array(first, dtype=bool)}
    out["t_host"] = np.array(th, dtype=np.float64) if t_host is not None else None
    return out


def table_from_frames(frames: Sequence, t_host: Sequence[float] | None = None) -> np.ndarray:
    """The table of the telemetry rows among stream.Frame objects (in order); t_host: the host
    receive time of each frame [s], or None."""
    a = frame_rows(frames, t_host)
    return telemetry_table(a["raw"], a["seq"], wide=a["wide"], index=a["index"],
                           decimation=a["decimation"], first=a["first"], t_host=a["t_host"])


def check_path(path: str | Path) -> Path:
    """The output path, if its extension is one write_table knows; else RfvError."""
    p = Path(path)
    if p.suffix.lower() not in FORMATS:
        raise RfvError(f"{p}: unknown output format {p.suffix or '(none)'!r}; use one of "
                       + ", ".join(FORMATS))
    return p


def write_table(path: str | Path, table: np.ndarray, digits: int = 15) -> Path:
    """Write a structured array (e.g. the telemetry table) as .csv, .npz or .mat.

    .csv: a header of column names, integers as integers, floats with `digits` significant
    digits (17 round-trips every double exactly; 15 reads better and is far below any
    resolution of the protocol); .npz (numpy) and .mat (MATLAB 5, rfv.protocol.mat5): one exact
    column vector per column.
    """
    p = check_path(path)
    names = list(table.dtype.names)
    try:
        if p.suffix.lower() == ".csv":
            from rfv.protocol.csv_fast import write_csv_path  # vectorised, exact fallback
            write_csv_path(p, table, digits)
        elif p.suffix.lower() == ".npz":
            with open(p, "wb") as fh:
                np.savez_compressed(fh, **{c: np.ascontiguousarray(table[c]) for c in names})
        else:
            from rfv.protocol.table_mat import write_mat  # + units and description structs

            with open(p, "wb") as fh:
                write_mat(fh, table)
    except OSError as exc:
        raise RfvError(f"cannot write {p}: {exc.strerror or exc}") from None
    return p


def read_table(path: str | Path, dtype: np.dtype = TELEMETRY_DTYPE) -> np.ndarray:
    """Read a table written by write_table (columns of `dtype`, in its order)."""
    p = check_path(path)
    ext = p.suffix.lower()
    if ext == ".csv":
        with open(p, newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader)
            rows = list(reader)
        cols = {name: [r[k] for r in rows] for k, name in enumerate(header)}
    elif ext == ".npz":
        with np.load(p) as z:
            cols = {k: z[k] for k in z.files}
    else:
        import scipy.io

        from rfv.protocol.table_mat import STRUCTS

        m = scipy.io.loadmat(p)
        cols = {k: np.asarray(v).reshape(-1) for k, v in m.items()
                if not k.startswith("__") and k not in STRUCTS}
    n = len(next(iter(cols.values()))) if cols else 0
    out = np.zeros(n, dtype=dtype)
    for name in dtype.names:
        if name not in cols and name in TIMELINE_DEFAULTS:
            out[name] = TIMELINE_DEFAULTS[name]
            continue
        if name not in cols:
            raise RfvError(f"{p}: column {name!r} missing")
        kind = dtype[name].kind
        out[name] = np.asarray(cols[name], dtype=np.float64 if kind == "f" else np.int64)
    return out
