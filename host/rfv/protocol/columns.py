"""The telemetry table's columns: names, order, wire-derived dtypes and units, without numpy.

rfv.protocol.table builds and writes the table (numpy) from these; the capture writer's JSON
schemas (rfv.capture.samples) need only the names, kinds and units, so a recording that has
not yet received telemetry does not import numpy.
"""

from __future__ import annotations

from rfv.protocol import generated as g

_TEL = g.MESSAGES["Telemetry"]
_FIELDS = {f.name: f for f in _TEL.fields}
FLAG_FIELD = next(f for f in _TEL.fields if f.bits == "TelemetryFlags")

BASE_COLUMNS = ["seq", "t_board", "sigma", "gamma", "alpha", "theta1", "theta2", "wx", "wy", "wz",
                "sigma_dot", "alpha_dot", "yF_dot", "sigma_dot_odom", "flags"]
FLAG_COLUMNS = [name for name, _ in sorted(g.BITS[FLAG_FIELD.bits].items(), key=lambda kv: kv[1])]
#: appended after `boot`: sample index, samples lost before the row, unresolved-gap flag,
#: decimation of the row (tables written before these columns existed read them as defaults)
TIMELINE_COLUMNS = ["index", "lost", "unresolved", "decimation"]
TIMELINE_DEFAULTS = {"index": -1, "lost": 0, "unresolved": 0, "decimation": 1}
TELEMETRY_COLUMNS = (BASE_COLUMNS + [f.name for f in _TEL.fields if f.name not in BASE_COLUMNS]
                     + FLAG_COLUMNS + ["boot"] + TIMELINE_COLUMNS)
UNITS = {c: (_FIELDS[c].unit if c in _FIELDS else "") for c in TELEMETRY_COLUMNS}


def column_dtype(name: str) -> str:
    """numpy dtype string of a table column: counters int64, flag bits and the flags byte
    uint8, scaled and f32 fields float64, other integer fields int64."""
    if name in ("seq", "boot", "index", "lost", "decimation"):
        return "<i8"
    if name == "unresolved":
        return "u1"
    if name in FLAG_COLUMNS or name == FLAG_FIELD.name:
        return "u1"
    f = _FIELDS[name]
    return "<f8" if (f.scale is not None or f.type == "f32") else "<i8"


def column_kind(name: str) -> str:
    """The numpy kind of column `name`: "f" (float), "i" (signed) or "u" (unsigned)."""
    return {"<f8": "f", "<i8": "i", "u1": "u"}[column_dtype(name)]
