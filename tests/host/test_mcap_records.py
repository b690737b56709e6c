"""rfv.capture.mcap_records reads the MCAP records the capture reader needs exactly as the
official mcap.records does: the same fields for every record of real captures (rfv's own
writer, and the official writer with each chunk compression and attachments, metadata and
several channels), and for every truncation of those records either both fail or both give
the same record."""

from __future__ import annotations

import io
import struct
import time

import pytest
from mcap import records as official
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.writer import CompressionType, Writer

from hostframes import stream_bytes
from rfv.capture import CaptureWriter
from rfv.capture import mcap_records as ours
from rfv.transport.events import LinkEvent

PARSERS = {Opcode.HEADER: (ours.read_header, official.Header),
           Opcode.SCHEMA: (ours.read_schema, official.Schema),
           Opcode.CHANNEL: (ours.read_channel, official.Channel),
           Opcode.METADATA: (ours.read_metadata, official.Metadata),
           Opcode.CHUNK: (ours.read_chunk, official.Chunk),
           Opcode.CHUNK_INDEX: (ours.read_chunk_index, official.ChunkIndex)}
FIELDS = {rec: [f for f in rec.__dataclass_fields__] for _, rec in PARSERS.values()}


def _records(data: bytes, pos: int = 8):
    """(opcode, body) of every top-level record after the magic, and of the records inside
    uncompressed chunks."""
    while pos + 9 <= len(data) - 8:
        op, length = struct.unpack_from("<BQ", data, pos)
        body = data[pos + 9:pos + 9 + length]
        yield op, body
        if op == Opcode.CHUNK:
            chunk = official.Chunk.read(ReadDataStream(io.BytesIO(body)))
            if chunk.compression == "":
                yield from _records(b"\0" * 8 + chunk.data + b"\0" * 8)
        pos += 9 + length


def _same(op, body) -> None:
    mine, theirs = PARSERS[op]
    try:
        want = theirs.read(ReadDataStream(io.BytesIO(body)))
    except Exception:
        with pytest.raises(Exception):
            mine(body)
        return
    got = mine(body)
    for name in FIELDS[theirs]:
        assert getattr(got, name) == getattr(want, name), (op, name)


def _rfv_capture(path) -> bytes:
    with CaptureWriter(str(path), metadata={"port": "loop://", "baud": "230400"}) as w:
        w.write_event(LinkEvent("opened", time.time_ns(), "loop://", "230400 baud 8N1"))
        data = stream_bytes(300, status_every=100)
        for k in range(0, len(data), 320):
            w.write_raw(time.time_ns(), data[k:k + 320])
        w.write_sent(time.time_ns(), b"\xa5\x01\x10\x00\x01\x00\x00")
    return path.read_bytes()


def _official_capture(compression) -> bytes:
    out = io.BytesIO()
    w = Writer(out, chunk_size=300, compression=compression)
    w.start(profile="test", library="official")
    s1 = w.register_schema("a.B", "jsonschema", b'{"type": "object"}')
    s2 = w.register_schema("", "", b"")
    c1 = w.register_channel("/a", "json", s1, {"k": "v", "\u00e9": "\u00fc"})
    c2 = w.register_channel("/b", "raw", s2)
    for i in range(40):
        w.add_message(c1 if i % 3 else c2, log_time=i, data=b'{"x": %d}' % i, publish_time=i)
    w.add_metadata("meta", {"a": "1", "b": ""})
    w.add_attachment(5, 6, "att", "application/octet-stream", b"\x00\x01")
    w.finish()
    return out.getvalue()


@pytest.mark.parametrize("source", ["rfv", "none", "lz4", "zstd"])
def test_every_record_reads_as_the_official_reader_reads_it(source, tmp_path):
    data = (_rfv_capture(tmp_path / "c.mcap") if source == "rfv" else
            _official_capture({"none": CompressionType.NONE, "lz4": CompressionType.LZ4,
                               "zstd": CompressionType.ZSTD}[source]))
    seen = set()
    for op, body in _records(data):
        if op in PARSERS:
            seen.add(op)
            _same(op, body)
    assert seen == set(PARSERS)  # each kind of record was compared


def test_truncated_records_fail_or_read_alike(tmp_path):
    cuts = set()
    for data in (_official_capture(CompressionType.NONE), _rfv_capture(tmp_path / "c.mcap")):
        for op, body in _records(data):
            if op in PARSERS and (op != Opcode.CHUNK or len(body) < 3000):  # (chunks: the small ones)
                for n in range(len(body)):
                    _same(op, body[:n])
                    cuts.add(op)
    assert cuts == set(PARSERS)
