"""Payload layouts from the generated message description, for both Python decoders.

generated.py describes every message once (MessageSpec: its FieldSpecs with type and offset).
This module derives from that one description the construct Struct the per-frame codec uses
(codec.py, stream.py) and the numpy dtype the vectorised decoder uses (bulk.py), so the two
paths cannot disagree on a layout.
"""

from __future__ import annotations

import construct as cs
import numpy as np

from rfv.protocol import generated as g

#: wire type -> construct field (little-endian)
CS_TYPES = {"u8": cs.Int8ul, "i8": cs.Int8sl, "u16": cs.Int16ul, "i16": cs.Int16sl,
            "u32": cs.Int32ul, "i32": cs.Int32sl, "f32": cs.Float32l}
#: wire type -> numpy dtype string (little-endian)
NP_TYPES = {"u8": "u1", "i8": "i1", "u16": "<u2", "i16": "<i2", "u32": "<u4", "i32": "<i4",
            "f32": "<f4"}


def payload_struct(spec: g.MessageSpec) -> cs.Struct:
    """construct Struct of a message's fixed payload (a batch message: its header fields)."""
    return cs.Struct(*[f.name / CS_TYPES[f.type] for f in spec.fields])


def payload_dtype(spec: g.MessageSpec) -> np.dtype:
    """numpy dtype of a message's fixed payload (a batch message: its header fields)."""
    return np.dtype({"names": [f.name for f in spec.fields],
                     "formats": [NP_TYPES[f.type] for f in spec.fields],
                     "offsets": [f.offset for f in spec.fields],
                     "itemsize": spec.payload_size})


#: message name -> construct Struct of its payload
STRUCTS: dict[str, cs.Struct] = {name: payload_struct(spec) for name, spec in g.MESSAGES.items()}
#: message name -> compiled parser of its payload (construct's compiled form of STRUCTS)
PARSERS = {name: s.compile() for name, s in STRUCTS.items()}
