"""Property tests (hypothesis): codec round trips, and the stream decoder under inserted,
dropped and flipped bytes and truncation: no exception, no false frame, and every frame the
damage did not touch is decoded (recovery within one frame, in fact with none lost).

The examples are derandomised (fixed), so a run is reproducible: a false frame is only
possible on a CRC-16 collision (2^-16 per damaged candidate), which none of them hits.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from rfv.protocol import bulk, codec, table, xbee
from rfv.protocol import generated as g
from rfv.protocol.payload import STRUCTS
from rfv.protocol.stream import StreamDecoder

SETTINGS = settings(max_examples=200, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
TEL = g.MESSAGES["Telemetry"]
SAT = 1 << g.BITS["TelemetryFlags"]["saturated"]


def field_values(spec: g.MessageSpec):
    """A strategy of physical values for every field: in range, beyond it, and at its edges."""
    out = {}
    for f in spec.fields:
        if f.type == "f32":
            out[f.name] = st.floats(width=32, allow_nan=False)
        elif f.scale is None:
            out[f.name] = st.integers(f.raw_min, f.raw_max)
        elif f.wrap:
            out[f.name] = st.floats(-1e4, 1e4)
        else:
            lo, hi = f.raw_min * f.scale, f.raw_max * f.scale
            out[f.name] = st.one_of(st.floats(lo, hi), st.floats(2 * lo - 1, 2 * hi + 1),
                                    st.sampled_from([lo, hi, math.inf, -math.inf, math.nan]))
    return st.fixed_dictionaries(out)


def check_round_trip(spec: g.MessageSpec, values: dict):
    payload, saturated = codec.encode_payload(spec.name, **values)
    assert len(payload) == spec.payload_size
    back = codec.decode_payload(spec.id, payload)
    any_sat = False
    for f in spec.fields:
        x, y = values[f.name], back[f.name]
        if f.type == "f32":
            assert y == np.float32(x)
        elif f.scale is None:
            if f.name != (spec.saturation_flag or ("",))[0]:
                assert y == x
        elif f.wrap:
            span = f.span * f.scale
            err = math.remainder(y - x, span)
            assert abs(err) <= f.scale / 2 * (1 + 1e-6) + 1e-9 * abs(x)
            assert f.raw_min * f.scale <= y < (f.raw_min + f.span) * f.scale
        else:
            lo, hi = f.raw_min * f.scale, f.raw_max * f.scale
            if math.isnan(x):
                assert y == 0
                any_sat = True
                continue
            q = x / f.scale
            out_of_range = math.isinf(q) or not f.raw_min <= round(q) <= f.raw_max
            any_sat |= out_of_range
            if out_of_range:
                assert y == (hi if x > 0 else lo)  # clamped to the nearer end
            else:
                assert abs(y - x) <= f.scale / 2 * (1 + 1e-9)  # within half a resolution step
    assert saturated == any_sat  # flagged exactly when a field was clamped (or NaN)
    if spec.saturation_flag:
        fname, bit = spec.saturation_flag
        want = values[fname] | (SAT if saturated else 0)
        assert back[fname] == want


@SETTINGS
@given(field_values(TEL))
def test_telemetry_round_trip(values):
    check_round_trip(TEL, values)


@SETTINGS
@given(field_values(g.MESSAGES["Status"]))
def test_status_round_trip(values):
    check_round_trip(g.MESSAGES["Status"], values)


@SETTINGS
@given(field_values(g.MESSAGES["Config"]))
def test_config_round_trip(values):
    check_round_trip(g.MESSAGES["Config"], values)


# ------------------------------------------------------------------------ stream under damage

def sent_frames(draw_list):
    frames = []
    for k, (kind, a, b) in enumerate(draw_list):
        seq = k & 0xFF
        if kind == 0:
            vals = dict(t_board=k * 0.002, flags=a & 0x3B, gamma=0.001 * b, sigma=0.01 * a, alpha=-0.02 * b,
                        theta1=0.5 * k, theta2=-0.5 * k, wx=0.01 * a, wy=0.001 * b, wz=1.0, sigma_dot=0.1,
                        alpha_dot=-0.1, yF_dot=0.0025 * a, sigma_dot_odom=0.2)
            frames.append(codec.encode_frame("Telemetry", seq, **vals))
        elif kind == 1:
            frames.append(codec.encode_frame("Ack", seq, code=1 + a % 4, cmd_seq=b & 0xFF, result=a % 4))
        else:
            st_vals = {f.name: 0 for f in g.MESSAGES["Status"].fields}
            st_vals.update(uptime=k * 0.5, config_hash=a * 7919 + b, cpu_load=0.001 * (a % 1000))
            frames.append(codec.encode_frame("Status", seq, **st_vals))
    return frames


frame_lists = st.lists(st.tuples(st.sampled_from([0, 0, 0, 1, 2]), st.integers(0, 10**6), st.integers(-100, 100)),
                       min_size=1, max_size=25)
damage_ops = st.lists(st.one_of(
    st.tuples(st.just("insert"), st.integers(0, 10**6), st.binary(min_size=1, max_size=40)),
    st.tuples(st.just("sync"), st.integers(0, 10**6), st.sampled_from([b"\xa5", b"\xa5\x1a\x01", b"\xa5\x20\x02", b"\xa5\x03\x11"])),
    st.tuples(st.just("drop"), st.integers(0, 10**6), st.integers(1, 40)),
    st.tuples(st.just("flip"), st.integers(0, 10**6), st.integers(0, 7)),
), max_size=6)


def apply_damage(data: bytes, ops, truncate):
    """Damaged bytes and, per byte, the index of the original byte (-1: inserted or flipped)."""
    b = list(data)
    origin = list(range(len(data)))
    for op, pos, arg in ops:
        pos = pos % (len(b) + 1)
        if op in ("insert", "sync"):
            b[pos:pos] = list(arg)
            origin[pos:pos] = [-1] * len(arg)
        elif op == "drop":
            del b[pos:pos + arg]
            del origin[pos:pos + arg]
        elif b:
            pos = pos % len(b)
            b[pos] ^= 1 << arg
            origin[pos] = -1
    if truncate is not None and b:
        cut = truncate % (len(b) + 1)
        b, origin = b[:cut], origin[:cut]
    return bytes(b), origin


def intact(frames, origin):
    """The frames whose bytes all survive, unchanged and contiguous, in the damaged stream."""
    where = {o: i for i, o in enumerate(origin) if o >= 0}
    out, start = [], 0
    for f in frames:
        i = where.get(start)
        if i is not None and origin[i:i + len(f)] == list(range(start, start + len(f))):
            out.append(f)
        start += len(f)
    return out


def feed_in_pieces(dec, data, pieces):
    got, k = [], 0
    for n in pieces or [len(data) or 1]:
        got += dec.feed(data[k:k + n])
        k += n
    got += dec.feed(data[k:])
    return got + dec.finish()


def rebuilt(f):
    return codec.frame_bytes(f.msg_id, f.seq, STRUCTS[f.name].build(f.raw))


@SETTINGS
@given(frame_lists, damage_ops, st.one_of(st.none(), st.integers(0, 10**6)),
       st.lists(st.integers(1, 70), max_size=30))
def test_stream_decoder_under_damage(spec, ops, truncate, pieces):
    frames = sent_frames(spec)
    data, origin = apply_damage(b"".join(frames), ops, truncate)
    dec = StreamDecoder(mode="plain")
    got = feed_in_pieces(dec, data, pieces)
    sent = set(frames)
    assert all(rebuilt(f) in sent for f in got)  # no false frame
    decoded = [rebuilt(f) for f in got]
    assert set(intact(frames, origin)) <= set(decoded)  # every undamaged frame is recovered
    event(f"crc failures: {min(dec.crc_failures, 3)}, frames lost: {min(len(frames) - len(decoded), 3)}")
    assert dec.bytes_discarded == len(data) - sum(map(len, decoded))
    r = bulk.decode_bytes(data, mode="plain")  # the bulk path agrees exactly
    assert np.array_equal(r.telemetry, table.table_from_frames(got))
    assert (r.frames, r.crc_failures, r.seq_gaps, r.bytes_discarded) == (
        dec.frames, dec.crc_failures, dec.seq_gaps, dec.bytes_discarded)


@SETTINGS
@given(frame_lists, st.sampled_from([xbee.RX_ZIGBEE, xbee.RX_64, xbee.RX_16]), st.booleans(),
       st.lists(st.integers(1, 84), min_size=1, max_size=40), st.lists(st.integers(1, 120), max_size=30),
       st.lists(st.tuples(st.integers(0, 10**6), st.integers(1, 30)), max_size=3))
def test_api_input_split_anywhere_and_damaged(spec, ftype, escaped, sizes, pieces, drops):
    frames = sent_frames(spec)
    plain = b"".join(frames)
    pk, i, k = [], 0, 0
    while i < len(plain):
        n = sizes[k % len(sizes)]
        pk.append(plain[i:i + n])
        i, k = i + n, k + 1
    api = b"".join(xbee.receive_packet(p, ftype, escaped=escaped) for p in pk)
    dec = StreamDecoder()
    got = feed_in_pieces(dec, api, pieces)
    assert dec.mode == "api" and [rebuilt(f) for f in got] == frames
    r = bulk.decode_bytes(api)
    assert np.array_equal(r.telemetry, table.table_from_frames(got)) and r.frames == len(frames)
    # damage in the API layer (bytes lost on the serial line): no exception, no false frame
    b = bytearray(api)
    for pos, n in drops:
        pos %= len(b) + 1
        del b[pos:pos + n]
    sent = set(frames)
    for mode in ("auto", "api"):
        dec = StreamDecoder(mode=mode)
        assert all(rebuilt(f) in sent for f in feed_in_pieces(dec, bytes(b), pieces))
    r = bulk.decode_bytes(bytes(b))
    assert r.frames <= len(frames)
