"""Payload layouts from the generated message description, for both Python decoders.

generated.py describes every message once (MessageSpec: its FieldSpecs with type and offset).
This module derives from that one description the standard-library `struct` layout that
unpacks one payload (codec.py's per-frame decode, batch headers), the construct Struct the
per-frame encoder builds payloads with (codec.py, batch.py) and the numpy dtype the vectorised
decoders use (bulk.py, block.py), so no two paths can disagree on a layout.

construct takes about 0.05 s to import and compile the Structs: `STRUCTS` and `PARSERS` are
built on first use (module __getattr__), so commands that only decode never pay for it.
"""

from __future__ import annotations

import struct
from typing import TYPE_CHECKING

from rfv.protocol import generated as g

if TYPE_CHECKING:  # annotations only: numpy is imported where arrays are made
    import numpy as np

#: wire type -> numpy dtype string (little-endian)
NP_TYPES = {"u8": "u1", "i8": "i1", "u16": "<u2", "i16": "<i2", "u32": "<u4", "i32": "<i4",
            "f32": "<f4"}
#: wire type -> struct format character (the format is little-endian, no alignment)
ST_TYPES = {"u8": "B", "i8": "b", "u16": "H", "i16": "h", "u32": "I", "i32": "i", "f32": "f"}


def payload_format(spec: g.MessageSpec) -> struct.Struct:
    """struct layout of a message's fixed payload (a batch message: its header fields), in
    field order, with pad bytes where the offsets leave gaps."""
    fmt, pos = "<", 0
    for f in sorted(spec.fields, key=lambda f: f.offset):
        if f.offset > pos:
            fmt += f"{f.offset - pos}x"
        fmt += ST_TYPES[f.type]
        pos = f.offset + f.size
    if spec.payload_size > pos:
        fmt += f"{spec.payload_size - pos}x"
    return struct.Struct(fmt)


def payload_dtype(spec: g.MessageSpec) -> np.dtype:
    """numpy dtype of a message's fixed payload (a batch message: its header fields)."""
    import numpy as np

    return np.dtype({"names": [f.name for f in spec.fields],
                     "formats": [NP_TYPES[f.type] for f in spec.fields],
                     "offsets": [f.offset for f in spec.fields],
                     "itemsize": spec.payload_size})


#: message name -> (struct layout of its payload, its field names in the layout's order)
UNPACKERS: dict[str, tuple[struct.Struct, tuple[str, ...]]] = {
    name: (payload_format(spec), tuple(f.name for f in sorted(spec.fields, key=lambda f: f.offset)))
    for name, spec in g.MESSAGES.items()}


def unpack_payload(spec: g.MessageSpec, payload) -> dict[str, int | float]:
    """The raw (wire) field values of a payload of exactly spec.payload_size bytes."""
    layout, names = UNPACKERS[spec.name]
    return dict(zip(names, layout.unpack(payload)))


def payload_struct(spec: g.MessageSpec):
    """construct Struct of a message's fixed payload (a batch message: its header fields)."""
    import construct as cs

    types = {"u8": cs.Int8ul, "i8": cs.Int8sl, "u16": cs.Int16ul, "i16": cs.Int16sl,
             "u32": cs.Int32ul, "i32": cs.Int32sl, "f32": cs.Float32l}

    return cs.Struct(*[f.name / types[f.type] for f in spec.fields])


def __getattr__(name: str):
    # STRUCTS: message name -> construct Struct of its payload;
    # PARSERS: message name -> construct's compiled parser of it
    if name == "STRUCTS":
        value = {n: payload_struct(spec) for n, spec in g.MESSAGES.items()}
    elif name == "PARSERS":
        value = {n: s.compile() for n, s in __getattr__("STRUCTS").items()}
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value
