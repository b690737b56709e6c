"""CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xorout 0; check 0x29B1).

The CRC covers len, msg_id, seq and payload (not the sync byte) and is sent little-endian.
`crc16` uses the standard library's binascii.crc_hqx (the same polynomial, non-reflected,
with the initial value given); CRC_TABLE is the byte-wise table the vectorised bulk decoder
uses (tests prove both agree with the bit-by-bit definition).
"""

from __future__ import annotations

import binascii

POLY = 0x1021
INIT = 0xFFFF


def crc16(data: bytes | bytearray | memoryview, crc: int = INIT) -> int:
    """CRC-16/CCITT-FALSE of `data`, continuing from `crc`."""
    return binascii.crc_hqx(data, crc)


def crc16_bitwise(data: bytes) -> int:
    """The definition, one bit at a time (slow; the reference the tests check against)."""
    crc = INIT
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ POLY) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def _table():
    """The byte-wise table as a read-only numpy uint16 array (built on first use of CRC_TABLE:
    the per-frame decoder needs no numpy)."""
    import numpy as np

    t = np.zeros(256, dtype=np.uint16)
    for i in range(256):
        c = i << 8
        for _ in range(8):
            c = ((c << 1) ^ POLY) & 0xFFFF if c & 0x8000 else (c << 1) & 0xFFFF
        t[i] = c
    t.setflags(write=False)
    return t


def __getattr__(name):
    if name == "CRC_TABLE":
        table = globals()["CRC_TABLE"] = _table()
        return table
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
