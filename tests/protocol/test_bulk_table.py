"""Bulk decoder = stream decoder (same frames, counters and table), the one unwrapping, and
the table writers."""

from __future__ import annotations

import random

import numpy as np
import pytest

from rfv.errors import RfvError
from rfv.protocol import bulk, codec, table, xbee
from rfv.protocol import generated as g
from rfv.protocol.stream import RESTART_MASK, decode_all

from rfv_protocol_testkit import damaged, rebooting, status_fields, stream_of, telemetry_fields


def assert_same(data: bytes, mode: str = "auto"):
    frames, dec = decode_all(data, mode)
    r = bulk.decode_bytes(data, mode)
    assert np.array_equal(table.table_from_frames(frames), r.telemetry)
    assert (r.frames, r.crc_failures, r.seq_gaps, r.bytes_discarded, r.restarts) == (
        dec.frames, dec.crc_failures, dec.seq_gaps, dec.bytes_discarded, dec.restarts)
    assert list(r.ids) == [f.msg_id for f in frames] and list(r.seqs) == [f.seq for f in frames]
    assert list(r.telemetry_offsets) == [f.offset for f in frames if f.name == "Telemetry"]
    assert [s["seq"] for s in r.status] == [f.seq for f in frames if f.name == "Status"]
    return r, dec


@pytest.mark.parametrize("seed", range(6))
def test_bulk_equals_stream_on_damaged_plain_streams(seed):
    r, _ = assert_same(damaged(seed))
    assert r.crc_failures > 0 and r.seq_gaps > 0 and r.bytes_discarded > 0


@pytest.mark.parametrize("seed", range(4))
def test_bulk_equals_stream_on_a_rebooting_board(seed):
    """Board resets mid-stream (seq and t_board restart, streaming_restarted): both decoders
    count the same restarts and no lost frames for them, and number and unwrap the boot
    segments identically; fed in pieces, the stream decoder agrees too."""
    data, resets = rebooting(seed)
    r, dec = assert_same(data)
    assert resets >= 3 and 1 <= r.restarts <= resets  # a damaged flagged frame is no restart
    clean, resets = rebooting(seed, damage=False)
    rc, _ = assert_same(clean)
    # only the half frame cut by each reset is damaged (a CRC failure if its header made it)
    assert resets >= 2 and rc.seq_gaps == 0 and rc.crc_failures <= resets and rc.restarts == resets
    t = rc.telemetry
    assert t["boot"][-1] == resets and np.all(np.diff(t["boot"]) >= 0)
    for b in range(resets + 1):  # each segment: seq from 0 (or its first), t_board forward
        seg = t[t["boot"] == b]
        assert np.all(np.diff(seg["t_board"]) > 0) and np.all(np.diff(seg["seq"]) >= 1)
        if b:
            assert seg["seq"][0] == 0 and seg["t_board"][0] == 0.0 and seg["streaming_restarted"][0]
    frames = []
    from rfv.protocol.stream import StreamDecoder
    sd = StreamDecoder()
    for i in range(0, len(data), 37):
        frames += sd.feed(data[i:i + 37])
    frames += sd.finish()
    assert np.array_equal(table.table_from_frames(frames), r.telemetry)
    assert (sd.seq_gaps, sd.restarts) == (r.seq_gaps, r.restarts)


def test_a_restart_is_not_counted_as_lost_frames():
    first = b"".join(codec.encode_frame("Telemetry", (200 + k) & 0xFF, **telemetry_fields(k)) for k in range(100))
    flagged = dict(telemetry_fields(0), flags=3 | 32)
    after = codec.encode_frame("Telemetry", 0, **flagged) + b"".join(
        codec.encode_frame("Telemetry", k, **telemetry_fields(k)) for k in range(1, 10))
    r, dec = assert_same(first + after)
    assert (r.seq_gaps, r.restarts) == (0, 1)
    assert r.telemetry["boot"].tolist() == [0] * 100 + [1] * 10
    assert r.telemetry["seq"][100:].tolist() == list(range(10)) and r.telemetry["t_board"][100] == 0.0
    # without the flag the same bytes are a gap of 55 frames and one continuous segment
    plain = codec.encode_frame("Telemetry", 0, **telemetry_fields(0))
    r2, _ = assert_same(first + plain + after[len(plain):])
    assert (r2.seq_gaps, r2.restarts) == (212, 0)  # 43 -> 0: 212 lost
    assert r2.telemetry["boot"].max() == 0 and r2.telemetry["seq"][100] == 299 + 213


@pytest.mark.parametrize("ftype, escaped", [(0x90, False), (0x90, True), (0x80, False), (0x81, True)])
def test_bulk_equals_stream_on_api_input(ftype, escaped):
    rng = random.Random(ftype)
    plain = damaged(ftype)
    pk, i = [], 0
    while i < len(plain):
        k = rng.randint(1, 84)
        pk.append(plain[i:i + k])
        i += k
    api = b"".join(xbee.receive_packet(p, ftype, escaped=escaped) for p in pk)
    r, dec = assert_same(api)
    assert r.mode == dec.mode == "api"
    rp = bulk.decode_bytes(plain, "plain")
    assert np.array_equal(r.telemetry, rp.telemetry) and r.crc_failures == rp.crc_failures


def test_overlapping_valid_frames_take_the_first_like_the_stream():
    """A whole telemetry frame inside a valid Config payload: both CRCs hold; the decoders
    take the Config (it starts first) and skip what is inside it."""
    inner = codec.encode_frame("Telemetry", 3, **telemetry_fields(3))
    spec = g.MESSAGES["Config"]
    payload = bytearray(spec.payload_size)
    payload[10:10 + len(inner)] = inner
    outer = codec.frame_bytes(spec.id, 2, bytes(payload))
    data = codec.encode_frame("Telemetry", 1, **telemetry_fields(1)) + outer + inner + outer[:40] + inner
    r, dec = assert_same(data, "plain")
    assert [int(i) for i in r.ids] == [1, spec.id, 1, 1]
    assert r.crc_failures == 1  # the truncated Config


def test_greedy_select_clusters():
    start = np.array([0, 5, 10, 40, 41, 100])
    end = np.array([32, 37, 42, 72, 73, 132])
    assert list(bulk.greedy_select(start, end)) == [0, 3, 5]
    assert list(bulk.greedy_select(np.array([0, 32]), np.array([32, 64]))) == [0, 1]


def test_unwrap_counts_by_mode():
    x = np.array([32000, -32000, 0, 32767, -32768], dtype=np.int16)
    assert list(table.unwrap_counts(x, 65536, "nearest")) == [32000, 33536, 65536, 65536 + 32767, 65536 + 32768]
    t = np.array([65000, 100, 50000, 10], dtype=np.uint16)
    assert list(table.unwrap_counts(t, 65536, "forward")) == [65000, 65636, 115536, 131082]
    s = np.array([254, 255, 1, 1], dtype=np.uint8)
    assert list(table.unwrap_counts(s, 256, "seq")) == [254, 255, 257, 513]


def test_table_columns_and_units():
    assert table.TELEMETRY_COLUMNS[:14] == ["seq", "t_board", "sigma", "gamma", "alpha", "theta1", "theta2",
                                            "wx", "wy", "wz", "sigma_dot", "alpha_dot", "yF_dot", "sigma_dot_odom"]
    assert {f.name for f in g.MESSAGES["Telemetry"].fields} <= set(table.TELEMETRY_COLUMNS)
    assert set(g.BITS["TelemetryFlags"]) <= set(table.TELEMETRY_COLUMNS)
    assert table.UNITS["sigma"] == "rad" and table.UNITS["yF_dot"] == "m/s"


@pytest.mark.parametrize("ext", [".csv", ".npz", ".mat"])
def test_write_read_round_trip(tmp_path, ext):
    data, _ = stream_of(300)
    t = bulk.decode_bytes(data).telemetry
    p = table.write_table(tmp_path / f"t{ext}", t, digits=17)
    back = table.read_table(p)
    assert np.array_equal(back, t)
    if ext == ".mat":
        import scipy.io

        m = scipy.io.loadmat(p)
        assert m["sigma"].shape == (len(t), 1)


def test_write_table_errors_are_one_line(tmp_path):
    t = np.zeros(1, table.TELEMETRY_DTYPE)
    with pytest.raises(RfvError, match="unknown output format"):
        table.write_table(tmp_path / "t.xlsx", t)
    with pytest.raises(RfvError, match="cannot write"):
        table.write_table(tmp_path / "missing" / "t.csv", t)


def test_status_and_other_messages_are_returned():
    data = (codec.encode_frame("Status", 0, **status_fields(3.0))
            + codec.encode_frame("Ack", 1, code=2, cmd_seq=9, result=0))
    r = bulk.decode_bytes(data)
    assert r.status[0]["uptime"] == pytest.approx(3.0) and r.status[0]["offset"] == 0
    assert r.other == [{"name": "Ack", "seq": 1, "offset": 38, "code": 2, "cmd_seq": 9, "result": 0}]
    assert len(r.telemetry) == 0 and r.telemetry.dtype == table.TELEMETRY_DTYPE


def _random_walk_raw(rng, n):
    """Wire integers of n Telemetry rows: wrapped fields take random steps of up to a third of
    their span (forward-only ones never step back), so they wrap many times; others are uniform."""
    raw = {}
    for f in g.MESSAGES["Telemetry"].fields:
        if f.wrap:
            step = rng.integers(0 if f.unwrap == "forward" else -f.span // 3, f.span // 3, n)
            raw[f.name] = ((np.cumsum(step) - f.raw_min) % f.span + f.raw_min).astype(np.int64)
        else:
            raw[f.name] = rng.integers(f.raw_min, f.raw_max + 1, n)
    return raw


def _consistent_seq(rng, raw, n):
    """Sequence numbers stepping 1..3 frames, and t_board stepping 2 ms per frame with them (the
    timeline checks the two against each other); returns the seq wire values."""
    steps = rng.integers(1, 4, n)
    raw["t_board"] = (np.cumsum(steps) * 20) % 65536
    return np.cumsum(steps) & 0xFF


def test_table_unwraps_across_its_internal_chunks():
    """telemetry_table works in chunks of rows; a long random walk through many wraps gives
    exactly the whole-column unwrap_counts result."""
    rng = np.random.default_rng(7)
    n = 3 * table._CHUNK + 123
    raw = _random_walk_raw(rng, n)
    raw["flags"] = raw["flags"] & ~RESTART_MASK  # no board restarts here (next test)
    seq = _consistent_seq(rng, raw, n)
    t = table.telemetry_table(raw, seq)
    assert np.array_equal(t["seq"], table.unwrap_counts(seq, 256, "seq"))
    for f in g.MESSAGES["Telemetry"].fields:
        want = table.unwrap_counts(raw[f.name], f.span, f.unwrap) if f.wrap else raw[f.name]
        assert np.array_equal(t[f.name], want * f.scale if f.scale else want), f.name
    assert np.ptp(t["sigma"]) > 20 * np.pi and np.all(np.diff(t["t_board"]) >= 0)


def test_table_unwraps_each_boot_segment_across_its_internal_chunks():
    """Restart rows (flagged, not the first) anywhere, also at a chunk boundary: every wrapped
    column equals unwrap_counts over each boot segment on its own."""
    rng = np.random.default_rng(8)
    n = 3 * table._CHUNK + 77
    raw = _random_walk_raw(rng, n)
    starts = [0, 5, table._CHUNK, table._CHUNK + 1, 2 * table._CHUNK + 300, n - 1]
    flags = raw["flags"] & ~RESTART_MASK
    flags[starts] |= RESTART_MASK
    raw["flags"] = flags
    seq = _consistent_seq(rng, raw, n)
    t = table.telemetry_table(raw, seq)
    bounds = starts[1:] + [n]
    assert np.bincount(t["boot"]).tolist() == [b - a for a, b in zip([0] + starts[1:], bounds)]
    edges = list(zip([0] + starts[1:], bounds))
    assert np.array_equal(t["seq"], np.concatenate([table.unwrap_counts(seq[a:b], 256, "seq") for a, b in edges]))
    for f in g.MESSAGES["Telemetry"].fields:
        if not f.wrap:
            continue
        want = np.concatenate([table.unwrap_counts(raw[f.name][a:b], f.span, f.unwrap) for a, b in edges])
        assert np.array_equal(t[f.name], want * f.scale), f.name
