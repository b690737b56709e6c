"""The telemetry table: columns, the one place where wrap fields and counters are unwrapped,
and the writers for .csv, .npz and .mat (used by `rfv decode` and `rfv export`).

Both decoders (stream.py frame by frame, bulk.py vectorised) build their table with
`telemetry_table`, so they unwrap identically (tests/protocol/test_table.py proves the two
tables equal). Unwrapping works on the integer wire values, exactly:
    angles (unwrap "nearest"): each step between received frames taken in [-span/2, span/2)
    t_board (unwrap "forward"): each step taken in [0, span) (the board clock never goes back)
    seq: each step taken in [1, 256] (as the gap count does: a repeated seq counts as 255 lost)
and the physical value is then unwrapped_raw * scale.

Board restarts (stream.py's rule: a row flagged streaming_restarted other than the first) start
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

_TEL = g.MESSAGES["Telemetry"]
_FIELDS = {f.name: f for f in _TEL.fields}
_FLAG_FIELD = next(f for f in _TEL.fields if f.bits == "TelemetryFlags")

BASE_COLUMNS = ["seq", "t_board", "sigma", "gamma", "alpha", "theta1", "theta2", "wx", "wy", "wz",
                "sigma_dot", "alpha_dot", "yF_dot", "sigma_dot_odom", "flags"]
FLAG_COLUMNS = [name for name, _ in sorted(g.BITS[_FLAG_FIELD.bits].items(), key=lambda kv: kv[1])]
TELEMETRY_COLUMNS = (BASE_COLUMNS + [f.name for f in _TEL.fields if f.name not in BASE_COLUMNS]
                     + FLAG_COLUMNS + ["boot"])
_RESTART_BIT = g.BITS[_FLAG_FIELD.bits]["streaming_restarted"]


def _column_dtype(name: str) -> str:
    if name in ("seq", "boot"):
        return "<i8"
    if name in FLAG_COLUMNS or name == _FLAG_FIELD.name:
        return "u1"
    f = _FIELDS[name]
    return "<f8" if (f.scale is not None or f.type == "f32") else "<i8"


TELEMETRY_DTYPE = np.dtype([(c, _column_dtype(c)) for c in TELEMETRY_COLUMNS], align=True)
UNITS = {c: (_FIELDS[c].unit if c in _FIELDS else "") for c in TELEMETRY_COLUMNS}


def boot_index(flags: np.ndarray) -> np.ndarray:
    """Boot segment (0, 1, ...) of each telemetry row from its flags (module doc)."""
    restart = (np.asarray(flags).astype(np.int64) >> _RESTART_BIT) & 1
    if restart.size:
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


def telemetry_table(raw: Mapping[str, np.ndarray], seq: np.ndarray) -> np.ndarray:
    """The table from the wire values of consecutive Telemetry frames (one array per field)."""
    n = len(seq)
    table = np.empty(n, dtype=TELEMETRY_DTYPE)  # every column is written below
    cols: list[tuple[str, np.ndarray, float | None, _Unwrap | None]] = [
        ("seq", np.asarray(seq), None, _Unwrap(256, "seq"))]
    for f in _TEL.fields:
        cols.append((f.name, np.asarray(raw[f.name]), f.scale,
                     _Unwrap(f.span, f.unwrap) if f.wrap else None))
    flags = np.asarray(raw[_FLAG_FIELD.name]).astype(np.uint8)
    bits = list(g.BITS[_FLAG_FIELD.bits].items())
    boot = boot_index(flags)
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


def table_from_frames(frames: Sequence) -> np.ndarray:
    """The table of the Telemetry frames among stream.Frame objects (in order)."""
    tel = [fr for fr in frames if fr.msg_id == _TEL.id]
    raw = {f.name: np.array([fr.raw[f.name] for fr in tel],
                            dtype=np.float64 if f.type == "f32" else np.int64) for f in _TEL.fields}
    return telemetry_table(raw, np.array([fr.seq for fr in tel], dtype=np.int64))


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
    resolution of the protocol); .npz (numpy) and .mat (MATLAB, scipy.io.savemat): one exact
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
        if name not in cols:
            raise RfvError(f"{p}: column {name!r} missing")
        kind = dtype[name].kind
        out[name] = np.asarray(cols[name], dtype=np.float64 if kind == "f" else np.int64)
    return out
