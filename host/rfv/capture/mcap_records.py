"""The MCAP records the capture reader parses: Header, Schema, Channel, Metadata, Chunk and
ChunkIndex (MCAP specification, "Records"), read from a record's body (the bytes after its
opcode and length) with struct.

Each `read_*` reads the fields in the order and with the rules of the official package's
`mcap.records.<Record>.read` (tests/host/test_mcap_records.py compares both on whole captures
and on every truncation of their records): little-endian integers, strings and byte fields
prefixed with their length (uint32; a chunk's records uint64), maps prefixed with their byte
length; a field cut short raises (Truncated or struct.error), except that a byte or string
field of which part is there comes back short, as the official reader returns it. The records
are NamedTuples with the official attribute names. Why not mcap.records itself: its two dozen
dataclasses take about 8 ms to define, a tenth of what `rfv stats` or `rfv replay
--to-port` of a small capture costs over Python's own start-up.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")


class Truncated(ValueError):
    """A record body that ends inside a field."""


class Header(NamedTuple):
    profile: str
    library: str


class Schema(NamedTuple):
    id: int
    name: str
    encoding: str
    data: bytes


class Channel(NamedTuple):
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict


class Metadata(NamedTuple):
    name: str
    metadata: dict


class Chunk(NamedTuple):
    message_start_time: int
    message_end_time: int
    uncompressed_size: int
    uncompressed_crc: int
    compression: str
    data: bytes


class ChunkIndex(NamedTuple):
    message_start_time: int
    message_end_time: int
    chunk_start_offset: int
    chunk_length: int
    message_index_offsets: dict
    message_index_length: int
    compression: str
    compressed_size: int
    uncompressed_size: int


class _Body:
    """Sequential reads from one record body."""

    __slots__ = ("buf", "pos")

    def __init__(self, buf) -> None:
        self.buf = buf
        self.pos = 0

    def take(self, n: int) -> bytes:
        """The next n bytes (fewer if the body ends first; none left: Truncated)."""
        if n == 0:
            return b""
        data = bytes(self.buf[self.pos:self.pos + n])
        if not data:
            raise Truncated(f"record ends at byte {self.pos}, {n} more bytes expected")
        self.pos += len(data)
        return data

    def u16(self) -> int:
        return _U16.unpack(self.take(2))[0]

    def u32(self) -> int:
        return _U32.unpack(self.take(4))[0]

    def u64(self) -> int:
        return _U64.unpack(self.take(8))[0]

    def string(self) -> str:
        return str(self.take(self.u32()), "utf-8")

    def string_map(self) -> dict:
        end = self.u32() + self.pos
        out = {}
        while self.pos < end:
            key = self.string()
            out[key] = self.string()
        return out


def read_header(body) -> Header:
    b = _Body(body)
    return Header(b.string(), b.string())


def read_schema(body) -> Schema:
    b = _Body(body)
    sid, name, encoding = b.u16(), b.string(), b.string()
    return Schema(sid, name, encoding, b.take(b.u32()))


def read_channel(body) -> Channel:
    b = _Body(body)
    cid, schema_id, topic, encoding = b.u16(), b.u16(), b.string(), b.string()
    return Channel(cid, schema_id, topic, encoding, b.string_map())


def read_metadata(body) -> Metadata:
    b = _Body(body)
    return Metadata(b.string(), b.string_map())


def read_chunk(body) -> Chunk:
    b = _Body(body)
    start, end, size, crc = b.u64(), b.u64(), b.u64(), b.u32()
    compression = b.string()
    return Chunk(start, end, size, crc, compression, b.take(b.u64()))


def read_chunk_index(body) -> ChunkIndex:
    b = _Body(body)
    start, end, offset, length = b.u64(), b.u64(), b.u64(), b.u64()
    stop = b.u32() + b.pos
    offsets = {}
    while b.pos < stop:
        channel = b.u16()
        offsets[channel] = b.u64()
    return ChunkIndex(start, end, offset, length, offsets, b.u64(), b.string(), b.u64(), b.u64())
