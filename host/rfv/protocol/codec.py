"""Per-frame codec: physical (SI) values <-> payload bytes <-> frames.

The layout comes only from generated.py (from protocol/messages.toml). Quantisation is the
rule the C++ encoder uses, step for step, so both give the same bytes:
    r = value / scale
    wrap field:     q = round_half_even(fmod(r, span)), brought into [raw_min, raw_max]
    other fields:   q = round_half_even(r), clamped to [raw_min, raw_max] (saturated)
    NaN (and +-inf for a wrap field): raw 0, saturated
A saturated field sets the message's saturation flag (Telemetry: flags bit `saturated`).
Decoding: raw * scale (unscaled integers stay int, f32 becomes float).
"""

from __future__ import annotations

import math
import struct
from typing import Any

from rfv.protocol import generated as g
from rfv.protocol import payload as _payload
from rfv.protocol.crc import crc16


class CodecError(ValueError):
    """A message, field or payload that does not match the definition."""


def quantise(spec: g.FieldSpec, value: Any) -> tuple[int | float, bool]:
    """(raw value for the wire, saturated?) for one field's physical value."""
    if spec.type == "f32":
        import numpy as np  # only the encoder's f32 rounding needs it

        with np.errstate(over="ignore"):  # beyond the float range: +-inf, as a C++ float cast gives
            return float(np.float32(value)), False
    scale = spec.scale if spec.scale is not None else 1.0
    if spec.scale is None and isinstance(value, int):
        r = float(value) if abs(value) < 2**53 else (math.inf if value > 0 else -math.inf)
    else:
        r = float(value) / scale
    if spec.wrap:
        if not math.isfinite(r):
            return 0, True
        q = round(math.fmod(r, float(spec.span)))
        if q < spec.raw_min:
            q += spec.span
        if q >= spec.raw_min + spec.span:
            q -= spec.span
        return q, False
    if math.isnan(r):
        return 0, True
    if r == math.inf or r > spec.raw_max + 1:
        return spec.raw_max, True
    if r == -math.inf or r < spec.raw_min - 1:
        return spec.raw_min, True
    q = round(r)
    if q > spec.raw_max:
        return spec.raw_max, True
    if q < spec.raw_min:
        return spec.raw_min, True
    return q, False


def physical(spec: g.FieldSpec, raw: int | float) -> int | float:
    """The SI value of one raw field value (wrapped: no unwrapping here)."""
    if spec.type == "f32":
        return float(raw)
    if spec.scale is None:
        return int(raw)
    return float(raw) * spec.scale


def message(name_or_id: str | int) -> g.MessageSpec:
    try:
        if isinstance(name_or_id, str):
            return g.MESSAGES[name_or_id]
        return g.MESSAGES_BY_ID[int(name_or_id)]
    except KeyError:
        raise CodecError(f"unknown message {name_or_id!r}") from None


def encode_payload(name: str, **fields: Any) -> tuple[bytes, bool]:
    """(payload bytes, saturated?) of message `name` from its physical field values."""
    spec = message(name)
    names = {f.name for f in spec.fields}
    missing = names - set(fields)
    extra = set(fields) - names
    if missing or extra:
        raise CodecError(f"{name}: missing fields {sorted(missing)}, unknown fields {sorted(extra)}")
    raw: dict[str, int | float] = {}
    saturated = False
    for f in spec.fields:
        raw[f.name], sat = quantise(f, fields[f.name])
        saturated |= sat
    if saturated and spec.saturation_flag:
        fname, bit = spec.saturation_flag
        bits_table = next(f.bits for f in spec.fields if f.name == fname)
        raw[fname] = int(raw[fname]) | (1 << g.BITS[bits_table][bit])
    return _payload.STRUCTS[name].build(raw), saturated


def frame_bytes(msg_id: int, seq: int, payload: bytes) -> bytes:
    """sync, len, msg_id, seq, payload, CRC-16 (little-endian) over len..payload."""
    if len(payload) > g.MAX_PAYLOAD:
        raise CodecError(f"payload of {len(payload)} bytes exceeds {g.MAX_PAYLOAD}")
    body = bytes((len(payload), msg_id & 0xFF, seq & 0xFF)) + bytes(payload)
    return bytes((g.SYNC,)) + body + struct.pack("<H", crc16(body))


def encode_frame(name: str, seq: int, **fields: Any) -> bytes:
    """One complete frame of message `name` with sequence number `seq` (mod 256)."""
    payload, _ = encode_payload(name, **fields)
    return frame_bytes(g.MESSAGES[name].id, seq, payload)


def decode_raw(msg_id: int, payload: bytes) -> dict[str, int | float]:
    """The raw (wire) field values of a payload (payload.unpack_payload: its struct layout)."""
    spec = message(msg_id)
    if len(payload) != spec.payload_size:
        raise CodecError(f"{spec.name}: payload of {len(payload)} bytes, expected {spec.payload_size}")
    return _payload.unpack_payload(spec, payload)


def physical_fields(msg_id: int, raw: dict[str, int | float]) -> dict[str, int | float]:
    spec = message(msg_id)
    return {f.name: physical(f, raw[f.name]) for f in spec.fields}


def decode_payload(msg_id: int, payload: bytes) -> dict[str, int | float]:
    """The physical (SI) field values of a payload; angles as sent (modulo 2 pi)."""
    return physical_fields(msg_id, decode_raw(msg_id, payload))
