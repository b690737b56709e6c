"""Damaged captures: the reader uses the chunk index, resynchronises on the next valid chunk,
says what was lost and where, and recovers everything intact; checked against what the official
`mcap` reader makes of the same file."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.stream_reader import CRCValidationError
from mcap.data_stream import ReadDataStream
from mcap.reader import breakup_chunk, make_reader
from mcap.records import Chunk, Message

from hostframes import stream_bytes
from hostsupport import record_bytes, rfv
from rfv.capture import read_capture, topics


def _official(path, topic=topics.TELEMETRY, validate_crcs=False):
    """Log times of the messages of `topic` the official reader gives."""
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=validate_crcs)
        return [m.log_time for _, _, m in reader.iter_messages(topics=[topic])]


def _chunks(path):
    with open(path, "rb") as f:
        return make_reader(f).get_summary().chunk_indexes


def _per_chunk(path, ci, topic):
    """Messages of `topic` in the chunk `ci` (from the undamaged file, official reader's parts)."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        ids = {c.id for c in summary.channels.values() if c.topic == topic}
        f.seek(ci.chunk_start_offset + 9)
        chunk = Chunk.read(ReadDataStream(f))
    return [r for r in breakup_chunk(chunk) if isinstance(r, Message) and r.channel_id in ids]


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A closed capture of 2500 frames, one chunk per 320-byte read (250 chunks)."""
    path = tmp_path_factory.mktemp("damage") / "good.mcap"
    data = stream_bytes(2500)
    record_bytes(path, data, flush_interval=0.0)
    return path, data


def _damaged(tmp_path, good, offset_fn, name):
    path, data = good
    whole = bytearray(path.read_bytes())
    offset_fn(whole)
    bad = tmp_path / name
    bad.write_bytes(bytes(whole))
    return bad


def test_flipped_chunk_opcode_loses_nothing_and_is_reported(tmp_path, good):
    path, data = good
    ci = _chunks(path)[len(_chunks(path)) // 2]

    def flip(b):
        b[ci.chunk_start_offset] ^= 0xFF
    bad = _damaged(tmp_path, good, flip, "opcode.mcap")
    official = _official(bad)
    cap = read_capture(bad, keep=(topics.TELEMETRY,))
    assert cap.state == "damaged" and cap.damaged
    assert cap.raw.data == data  # every byte recovered through the index
    assert len(cap.messages[topics.TELEMETRY]) == len(official) == 2500
    assert len(cap.damages) == 1 and cap.damages[0].start == ci.chunk_start_offset
    assert cap.samples_lost == 0
    assert "no samples lost" in cap.damage_report()[0]
    # the command says so: table complete, exit status 1, one warning line naming the damage
    out = tmp_path / "opcode.csv"
    r = rfv("export", str(bad), "-o", str(out))
    assert r.returncode == 1, r.stderr
    assert f"damaged (1 damaged stretch, first at byte {ci.chunk_start_offset}" in r.stderr
    assert "0 telemetry samples lost" in r.stderr
    assert len(np.genfromtxt(out, delimiter=",", names=True)) == 2500


def test_damaged_chunk_contents_lose_that_chunk_only(tmp_path, good):
    path, data = good
    cis = _chunks(path)
    ci = cis[100]
    lost_tel = _per_chunk(path, ci, topics.TELEMETRY)
    lost_raw = _per_chunk(path, ci, topics.RAW)
    assert len(lost_tel) == 10 and len(lost_raw) == 1

    def smash(b):
        mid = ci.chunk_start_offset + ci.chunk_length // 2
        for k in range(mid, mid + 8):
            b[k] ^= 0x5A
    bad = _damaged(tmp_path, good, smash, "contents.mcap")
    with pytest.raises(CRCValidationError, match="crc validation failed"):
        _official(bad, validate_crcs=True)  # the official reader gives up at the damaged chunk
    cap = read_capture(bad, keep=(topics.TELEMETRY,))
    assert cap.state == "damaged"
    hole = data.index(lost_raw[0].data)
    assert cap.raw.data == data[:hole] + data[hole + len(lost_raw[0].data):]
    assert list(cap.raw.holes) == [hole]
    assert len(cap.messages[topics.TELEMETRY]) == 2500 - 10
    (d,) = cap.damages
    assert (d.start, d.end, d.samples, d.exact) == (ci.chunk_start_offset,
                                                    ci.chunk_start_offset + ci.chunk_length, 10, True)
    assert "10 telemetry samples lost" in cap.notice()
    # stats: the hole is capture damage, not radio loss
    r = rfv("stats", str(bad), "--json")
    assert r.returncode == 1, r.stderr
    s = json.loads(r.stdout)
    assert s["state"] == "damaged" and s["frames_lost_damage"] == 10
    assert s["frames_lost"] == 0  # no radio loss: the 10-frame sequence gap is the hole
    assert "frames lost   0 (sequence gaps); 10 more in 1 damaged stretch of the file" in \
        rfv("stats", str(bad)).stdout


def test_damaged_first_chunk_reads_the_rest_through_the_summary(tmp_path, good):
    path, data = good
    ci = _chunks(path)[0]  # holds the schemas and channel definitions and the first read

    def smash(b):
        for k in range(ci.chunk_start_offset + 60, ci.chunk_start_offset + 70):
            b[k] ^= 0xFF
    bad = _damaged(tmp_path, good, smash, "first.mcap")
    cap = read_capture(bad, keep=(topics.TELEMETRY,))
    assert cap.state == "damaged" and topics.RAW in cap.channels
    first = _per_chunk(path, ci, topics.RAW)
    skipped = sum(len(m.data) for m in first)
    assert cap.raw.data == data[skipped:]
    assert cap.damages[0].start == ci.chunk_start_offset


def test_unclosed_capture_resynchronises_on_the_next_valid_chunk(tmp_path):
    data = stream_bytes(2000)
    path = tmp_path / "unclosed.mcap"
    w = record_bytes(path, data, flush_interval=0.0, close=False)
    w.flush()  # killed: no summary, no chunk index
    whole = bytearray(path.read_bytes())
    # zero 3000 bytes in the middle: the end of one chunk, a few whole ones, the start of one.
    # k is inside a chunk (50 bytes before its end): bytes zeroed in a record the reader does
    # not check (a message index after a chunk) are no damage to the data, so starting there
    # would make where the damage is seen depend on the file's record layout.
    off, k = 8, None
    while k is None and off + 9 <= len(whole):
        op, ln = whole[off], int.from_bytes(whole[off + 1:off + 9], "little")
        if op == 0x06 and off >= len(whole) // 2:  # a chunk record in the second half
            k = off + 9 + ln - 50
        off += 9 + ln
    assert k is not None
    for j in range(k, k + 3000):
        whole[j] = 0
    bad = tmp_path / "unclosed-bad.mcap"
    bad.write_bytes(bytes(whole))
    cap = read_capture(bad)
    assert cap.state == "damaged" and not cap.closed
    (d,) = cap.damages
    assert d.start <= k and d.end >= k + 3000
    # what is missing is whole reads, in one hole, and everything after it was read
    hole = int(cap.raw.holes[0])
    head, tail = cap.raw.data[:hole], cap.raw.data[hole:]
    assert data.startswith(head) and data.endswith(tail)
    missing = len(data) - len(cap.raw.data)
    assert missing > 0 and missing % 320 == 0 and len(tail) > len(data) // 3
    # estimated from the host-time gap (reads of 10 samples every 20 ms): right here
    assert not d.exact and d.samples == missing // 320 * 10 and missing // 320 >= 2
    assert f"about {d.samples} telemetry samples lost" in cap.notice()


def test_truncated_tail_is_read_up_to_the_cut(tmp_path, good):
    path, data = good
    whole = path.read_bytes()
    ci = _chunks(path)[-1]
    bad = tmp_path / "cut.mcap"
    bad.write_bytes(whole[:ci.chunk_start_offset + 20])
    cap = read_capture(bad)
    assert cap.state == "truncated" and cap.stop_offset == ci.chunk_start_offset
    last = _per_chunk(path, ci, topics.RAW)
    assert cap.raw.data == data[:len(data) - sum(len(m.data) for m in last)]
    assert f"truncated at byte {ci.chunk_start_offset} of {len(whole[:ci.chunk_start_offset + 20])}" \
        in cap.notice()
