"""Capture writer and reader: round trip, standard MCAP readers, crash safety, damage, disk full."""

from __future__ import annotations

import errno
import io
import json
import os
import random
import subprocess
import time
import uuid

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from hostframes import PERIOD, stream_bytes
from hostsupport import record_bytes
from rfv.capture import CaptureWriter, read_capture
from rfv.capture import topics
from rfv.capture.stream_table import TelemetryAccumulator
from rfv.errors import RfvError
from rfv.protocol.bulk import decode_bytes
from rfv.protocol.stream import DETECT_WINDOW, StreamDecoder
from rfv.protocol.table import TELEMETRY_COLUMNS
from rfv.transport.events import LinkEvent


def test_round_trip_keeps_every_byte_and_decoded_sample(tmp_path):
    data = stream_bytes(2000, status_every=500)
    path = tmp_path / "a.mcap"
    record_bytes(path, data)
    cap = read_capture(path, keep=(topics.TELEMETRY,))
    assert cap.state == "complete" and cap.notice() is None
    assert cap.raw.data == data
    assert cap.metadata["port"] == "test" and cap.metadata["protocol_version"] == "1"
    assert cap.counts[topics.TELEMETRY] == 2000
    assert cap.counts["/rfv/status"] == 4
    # the JSON samples are the rows of the bulk decoder's table of the same bytes
    table = decode_bytes(data).telemetry
    rows = [json.loads(d) for _, _, d in cap.messages[topics.TELEMETRY]]
    for col in TELEMETRY_COLUMNS:
        np.testing.assert_array_equal(np.array([r[col] for r in rows]), table[col])
    status = [json.loads(d) for _, _, d in cap.messages["/rfv/status"]]
    assert [s["fw_minor"] for s in status] == [2, 2, 2, 2]
    assert [e.kind for e in cap.link_events] == ["opened"]


def test_standard_mcap_reader_reads_channels_and_json_schemas(tmp_path):
    """What Foxglove and PlotJuggler rely on: json message encoding, jsonschema schemas,
    a summary, every message readable with the mcap library's own reader."""
    path = tmp_path / "b.mcap"
    record_bytes(path, stream_bytes(600, status_every=300))
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        chans = {c.topic: c for c in summary.channels.values()}
        assert chans[topics.TELEMETRY].message_encoding == "json"
        schema = summary.schemas[chans[topics.TELEMETRY].schema_id]
        assert schema.encoding == "jsonschema" and schema.name == "rfv.Telemetry"
        js = json.loads(schema.data)
        assert set(js["properties"]) >= set(TELEMETRY_COLUMNS)
        assert js["properties"]["sigma"]["type"] == "number"
        assert "[rad]" in js["properties"]["sigma"]["description"]
        assert summary.schemas[chans[topics.RAW].schema_id].name == "rfv.RawBytes"
        n = 0
        for _schema, channel, message in reader.iter_messages(topics=[topics.TELEMETRY]):
            sample = json.loads(message.data)
            assert set(sample) == set(js["required"])
            assert message.publish_time > 0
            n += 1
        assert n == 600
        assert summary.statistics.channel_message_counts[chans["/rfv/status"].id] == 2


def test_a_recording_without_data_syncs_twice(tmp_path, monkeypatch):
    """The header is written but not fsync'ed (nothing is recorded yet), the "opened" event is
    fsync'ed, the "closed" event goes to the OS and close() fsyncs it with the summary: two
    fsyncs for a recording that received nothing, and the file reads complete."""
    calls = []
    real_fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.append(fd), real_fsync(fd)))
    path = tmp_path / "empty.mcap"
    w = CaptureWriter(str(path))
    assert calls == [] and path.stat().st_size > 0  # the header is in the file
    w.write_event(LinkEvent("opened", time.time_ns(), "loop://", "230400 baud 8N1"))
    assert len(calls) == 1
    w.write_event(LinkEvent("closed", time.time_ns(), "loop://"))
    assert len(calls) == 1
    w.close()
    assert len(calls) == 2
    cap = read_capture(str(path))
    assert cap.state == "complete" and [e.kind for e in cap.link_events] == ["opened", "closed"]


def test_publish_time_follows_the_board_clock(tmp_path):
    path = tmp_path / "c.mcap"
    record_bytes(path, stream_bytes(1000), piece=320)
    cap = read_capture(path, keep=(topics.TELEMETRY,))
    pub = np.array([p for _, p, _ in cap.messages[topics.TELEMETRY]])
    # 2 ms apart exactly (board clock), although ten frames share each receive time
    np.testing.assert_array_equal(np.diff(pub), np.full(999, 2_000_000))
    log = np.array([t for t, _, _ in cap.messages[topics.TELEMETRY]])
    # one receive time per 320-byte read, except the reads the decoder's plain/API
    # detection holds back (DETECT_WINDOW bytes), whose frames arrive with the next read
    assert len(np.unique(log)) == 100 - DETECT_WINDOW // 320


def test_accumulator_unwraps_across_batches_like_the_bulk_decoder():
    """Angles past +-pi and t_board past its 6.5536 s wrap, fed in random pieces."""
    from rfv.protocol.codec import encode_frame
    from hostframes import telemetry_fields
    frames = []
    for i in range(4000):  # 8 s: t_board wraps once
        f = telemetry_fields(i)
        f["sigma"] = (0.004 * i + np.pi) % (2 * np.pi) - np.pi  # many full turns, wrapped
        f["theta1"] = (-0.01 * i + np.pi) % (2 * np.pi) - np.pi
        frames.append(encode_frame("Telemetry", i % 256, **f))
    data = b"".join(frames)
    want = decode_bytes(data).telemetry
    rng = random.Random(5)
    dec, acc, parts = StreamDecoder(), TelemetryAccumulator(), []
    k = 0
    while k < len(data):
        n = rng.randint(1, 700)
        parts.append(acc.feed(dec.feed(data[k:k + n])))
        k += n
    parts.append(acc.feed(dec.finish()))
    got = np.concatenate(parts)
    assert got["t_board"][-1] == pytest.approx(3999 * PERIOD)
    assert got["sigma"][-1] == pytest.approx(0.004 * 3999, abs=1e-4)
    for col in TELEMETRY_COLUMNS:
        np.testing.assert_array_equal(got[col], want[col])


def test_accumulator_starts_a_boot_segment_where_the_board_restarted():
    """Two board reboots (streaming_restarted frames, seq and t_board start again) inside a
    stream fed in random pieces: the same rows, boot column and unwrap as the bulk decoder."""
    from rfv.protocol import generated as g
    from rfv.protocol.codec import encode_frame
    from hostframes import telemetry_fields
    restarted = 1 << g.BITS["TelemetryFlags"]["streaming_restarted"]
    frames, seq, t0 = [], 0, 0
    for i in range(3000):
        if i in (1200, 2100):  # reboot: counters start again
            seq, t0 = 0, i
        f = telemetry_fields(i - t0)
        f["theta1"] = (0.01 * i + np.pi) % (2 * np.pi) - np.pi
        if i in (0, 1200, 2100):
            f["flags"] |= restarted
        frames.append(encode_frame("Telemetry", seq % 256, **f))
        seq += 1
    data = b"".join(frames)
    want = decode_bytes(data).telemetry
    assert list(np.unique(want["boot"])) == [0, 1, 2]
    rng = random.Random(8)
    dec, acc, parts = StreamDecoder(), TelemetryAccumulator(), []
    k = 0
    while k < len(data):
        n = rng.randint(1, 900)
        parts.append(acc.feed(dec.feed(data[k:k + n])))
        k += n
    got = np.concatenate(parts)
    assert got["boot"][1199] == 0 and got["boot"][1200] == 1 and got["boot"][-1] == 2
    for col in TELEMETRY_COLUMNS:
        np.testing.assert_array_equal(got[col], want[col], err_msg=col)


def test_unclosed_recording_reads_everything_flushed(tmp_path):
    path = tmp_path / "d.mcap"
    data = stream_bytes(1500)
    w = record_bytes(path, data, close=False)
    w.flush()  # what the 0.5 s timer does; then the process dies (no close, no summary)
    cap = read_capture(path)
    assert cap.state == "unclosed"
    assert cap.raw.data == data
    assert "was not closed" in cap.notice()


def test_truncated_file_reads_up_to_the_cut_and_says_where(tmp_path):
    path = tmp_path / "e.mcap"
    data = stream_bytes(3000)
    record_bytes(path, data, flush_interval=0.0)  # one chunk per read: many cut points
    whole = path.read_bytes()
    previous = -1
    for cut in (len(whole) // 3, len(whole) // 2, len(whole) - 200):
        bad = tmp_path / f"cut{cut}.mcap"
        bad.write_bytes(whole[:cut])
        cap = read_capture(bad)
        assert cap.state in ("truncated", "unclosed")
        assert cap.stop_offset <= cut
        got = cap.raw.data
        assert data.startswith(got) and len(got) > previous
        previous = len(got)
        if cap.state == "truncated":
            assert f"at byte {cap.stop_offset} of {cut}" in cap.notice()
    # damage inside the file (not at its end): flip bytes in the middle of a chunk
    mid = bytearray(whole)
    for k in range(len(whole) // 2, len(whole) // 2 + 40):
        mid[k] ^= 0xFF
    bad = tmp_path / "flipped.mcap"
    bad.write_bytes(bytes(mid))
    cap = read_capture(bad)
    # the damaged chunk is reported and skipped; everything before and after it is read
    assert cap.state == "damaged" and len(cap.damages) >= 1
    assert cap.damages[0].start <= len(whole) // 2 < cap.damages[-1].end
    hole = int(cap.raw.holes[0])
    assert data.startswith(cap.raw.data[:hole]) and data.endswith(cap.raw.data[hole:])
    assert 0 < len(data) - len(cap.raw.data) <= 2 * 320


def test_not_a_capture(tmp_path):
    text = tmp_path / "notes.mcap"
    text.write_text("seq,t_board\n1,2\n")
    with pytest.raises(RfvError, match="not an rfv capture .not an MCAP file"):
        read_capture(text)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(RfvError, match="is empty"):
        read_capture(empty)
    other = tmp_path / "other.mcap"
    with open(other, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("x", "jsonschema", b"{}")
        cid = w.register_channel("/camera", "json", sid)
        w.add_message(cid, log_time=1, publish_time=1, data=b"{}")
        w.finish()
    with pytest.raises(RfvError, match="MCAP file but not an rfv capture"):
        read_capture(other)
    with pytest.raises(RfvError, match="cannot read .*No such file"):
        read_capture(tmp_path / "missing.mcap")


class FullDisk(io.RawIOBase):
    """A file that accepts `limit` bytes, then fails like a full disk (ENOSPC)."""

    def __init__(self, path, limit: int):
        self.f = open(path, "wb")
        self.limit = limit
        self.written = 0

    def writable(self):
        return True

    def write(self, b):
        room = self.limit - self.written
        if room <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = min(room, len(b))
        self.f.write(bytes(b[:n]))
        self.f.flush()
        self.written += n
        return n

    def fileno(self):
        return self.f.fileno()

    def seekable(self):
        return True

    def seek(self, pos, whence=0):
        if (pos, whence) != (0, 1):
            raise OSError(errno.ESPIPE, "only tell() is supported")
        return self.written

    def tell(self):
        return self.written

    def close(self):
        self.f.close()
        super().close()


def _fill_until_error(w: CaptureWriter, data: bytes) -> tuple[str, int]:
    dec = StreamDecoder()
    flushed = 0
    with pytest.raises(RfvError) as err:
        for k in range(0, len(data), 320):
            chunk = data[k:k + 320]
            w.write_raw(1_700_000_000_000_000_000 + k * 62_500, chunk)
            w.write_frames(1, dec.feed(chunk))
            if k % 3200 == 0:
                flushed_before = w.raw_bytes_flushed
                w.flush()
                flushed = max(flushed, flushed_before)
        w.close()
    return str(err.value), w.raw_bytes_flushed


def test_full_disk_fault_injection_keeps_what_was_written(tmp_path):
    path = tmp_path / "full.mcap"
    data = stream_bytes(20000)
    w = CaptureWriter(str(path), stream=io.BufferedWriter(FullDisk(path, 60_000)),
                      flush_interval=3600)
    message, kept = _fill_until_error(w, data)
    assert f"writing {path} failed: No space left on device" in message
    assert "readable up to there" in message
    cap = read_capture(path)
    assert cap.state in ("truncated", "unclosed")
    assert data.startswith(cap.raw.data)
    assert len(cap.raw.data) >= kept > 0


def test_full_disk_on_a_real_tiny_tmpfs(tmp_path):
    mnt = tmp_path / "tiny"
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=96k", "tmpfs",
                                            str(mnt)], capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root); the fault-injection test covers it")
    try:
        path = mnt / f"{uuid.uuid4().hex}.mcap"
        data = stream_bytes(40000)
        w = CaptureWriter(str(path), flush_interval=3600)
        message, kept = _fill_until_error(w, data)
        assert "No space left on device" in message
        cap = read_capture(path)
        assert cap.state in ("truncated", "unclosed")
        assert data.startswith(cap.raw.data) and len(cap.raw.data) >= kept > 0
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


def test_unwritable_path_and_existing_file(tmp_path):
    with pytest.raises(RfvError, match="cannot write .*No such file or directory"):
        CaptureWriter(str(tmp_path / "no" / "dir" / "x.mcap"))
    existing = tmp_path / "x.mcap"
    existing.write_bytes(b"precious")
    with pytest.raises(RfvError, match="exists .use --overwrite"):
        CaptureWriter(str(existing))
    assert existing.read_bytes() == b"precious"


def test_an_unreadable_header_costs_only_that_record(tmp_path):
    """Bad UTF-8 in the header's library string: the header is skipped whole (its length is
    sound) and the metadata record after it (port, baud) is still read; nothing else is lost."""
    from rfv.capture import CaptureWriter, read_capture
    from rfv.transport.events import LinkEvent
    from hostframes import stream_bytes

    path = tmp_path / "hdr.mcap"
    data = stream_bytes(200)
    with CaptureWriter(str(path), metadata={"port": "/dev/ttyUSB7", "baud": "230400"}) as w:
        w.write_event(LinkEvent("opened", time.time_ns(), "/dev/ttyUSB7", "230400 baud 8N1"))
        w.write_raw(time.time_ns(), data)
    good = read_capture(str(path))
    blob = bytearray(path.read_bytes())
    k = blob.index(b"rfv ")  # the header's library string, "rfv <version>"
    assert k < 64
    blob[k + 1] = 0xFF
    path.write_bytes(bytes(blob))
    cap = read_capture(str(path))
    assert cap.metadata["port"] == "/dev/ttyUSB7" and cap.metadata["baud"] == "230400"
    assert cap.raw.data == data and cap.counts == good.counts
    assert cap.state == "damaged" and cap.damage.startswith("unreadable header record")
    assert [(d.samples, d.exact) for d in cap.damages] == [(0, True)]
