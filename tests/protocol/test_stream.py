"""StreamDecoder: splits anywhere, resynchronises, never yields a bad frame, counts gaps,
detects the input form (plain, XBee API 0x90/0x80/0x81, escaped or not)."""

from __future__ import annotations

import random

import pytest

from rfv.protocol import codec, xbee
from rfv.protocol.stream import DETECT_WINDOW, StreamDecoder, decode_all

from rfv_protocol_testkit import stream_of, telemetry_fields


def ids(frames):
    return [(f.msg_id, f.seq, tuple(f.raw.values())) for f in frames]


def test_byte_by_byte_equals_all_at_once():
    data, sent = stream_of(120)
    whole, _ = decode_all(data, mode="plain")
    dec = StreamDecoder(mode="plain")
    one = [f for b in data for f in dec.feed(bytes([b]))] + dec.finish()
    assert ids(one) == ids(whole) and len(whole) == 120
    assert [f.offset for f in whole] == [sum(map(len, sent[:k])) for k in range(120)]


def test_resync_after_garbage_and_truncation_without_losing_the_next_frame():
    a = codec.encode_frame("Telemetry", 1, **telemetry_fields(1))
    b = codec.encode_frame("Telemetry", 2, **telemetry_fields(2))
    c = codec.encode_frame("Telemetry", 9, **telemetry_fields(3))
    # a false sync with a valid header right before b, a truncated frame before c
    data = b"\x00\xa5garbage" + a + b"\xa5\x1a\x01" + b + a[:17] + c + b"\xa5\x1a"
    frames, dec = decode_all(data, mode="plain")
    assert [f.seq for f in frames] == [1, 2, 9]
    assert dec.crc_failures == 2  # the false header and the truncated frame
    assert dec.seq_gaps == 6  # 3..8 lost
    assert dec.bytes_discarded == len(data) - 3 * 32


def test_corrupted_frames_are_never_yielded():
    data, sent = stream_of(50, status_every=0)
    buf = bytearray(data)
    for k in range(0, 50, 5):
        buf[k * 32 + 10] ^= 0x40
    frames, dec = decode_all(bytes(buf), mode="plain")
    assert len(frames) == 40 and dec.crc_failures == 10 and dec.seq_gaps == 9  # frame 0: unseen
    assert all(codec.encode_frame(f.name, f.seq, **{**f.fields}) in sent for f in frames)


def packets(data, rng, n=84):
    out, i = [], 0
    while i < len(data):
        k = rng.randint(1, n)
        out.append(data[i:i + k])
        i += k
    return out


@pytest.mark.parametrize("ftype", [xbee.RX_ZIGBEE, xbee.RX_64, xbee.RX_16])
@pytest.mark.parametrize("escaped", [False, True])
def test_api_forms_are_detected_and_frames_split_across_packets_decode(ftype, escaped):
    rng = random.Random(ftype + escaped)
    data, sent = stream_of(300)
    api = b"".join(xbee.receive_packet(p, ftype, escaped=escaped) for p in packets(data, rng))
    api = xbee.api_frame(b"\x8a\x06") + api  # a modem status frame first: skipped
    dec = StreamDecoder()
    frames = []
    i = 0
    while i < len(api):
        k = rng.randint(1, 200)
        frames += dec.feed(api[i:i + k])
        i += k
    frames += dec.finish()
    plain, _ = decode_all(data, mode="plain")
    assert dec.mode == "api" and ids(frames) == ids(plain) and len(frames) == 300
    assert dec.crc_failures == 0 and dec.seq_gaps == 0 and dec.bytes_discarded == 0
    # offsets point at the API frame that carried each frame's first byte
    assert all(api[f.offset] == xbee.START for f in frames)


def test_plain_is_decided_after_the_window_and_frames_are_held_until_then():
    data, _ = stream_of(100)
    dec = StreamDecoder()
    assert dec.feed(data[:DETECT_WINDOW - 1]) == [] and dec.mode is None
    got = dec.feed(data[DETECT_WINDOW - 1:])
    assert dec.mode == "plain" and len(got) == 100


def test_short_plain_input_is_decided_at_finish():
    f = codec.encode_frame("Ack", 5, code=1, cmd_seq=4, result=0)
    dec = StreamDecoder()
    assert dec.feed(f) == []
    out = dec.finish()
    assert dec.mode == "plain" and [(x.name, x.fields["cmd_seq"]) for x in out] == [("Ack", 4)]


def test_lost_radio_packet_costs_only_the_frames_in_it():
    rng = random.Random(5)
    data, _ = stream_of(200, status_every=0)
    pk = packets(data, rng)
    lost = 10
    api = b"".join(xbee.receive_packet(p, escaped=True) for k, p in enumerate(pk) if k != lost)
    frames, dec = decode_all(api)
    start = sum(map(len, pk[:lost]))
    end = start + len(pk[lost])
    hit = {k for k in range(200) if k * 32 < end and (k + 1) * 32 > start}
    assert [f.seq for f in frames] == [k for k in range(200) if k not in hit]
    assert dec.seq_gaps == len(hit)


def test_unknown_mode_is_refused():
    with pytest.raises(ValueError):
        StreamDecoder(mode="serial")


def test_receive_packets_equals_receive_packet_per_packet():
    rng = random.Random(5)
    rfs = [bytes(rng.randrange(256) for _ in range(rng.randrange(0, 120))) for _ in range(200)]
    rfs.append(b"\x7e\x7d\x11\x13" * 10)  # bytes API mode 2 would escape: mode 1 carries them as they are
    src = 0x0013A20041B2C3D4
    assert xbee.receive_packets(rfs, src64=src) == b"".join(xbee.receive_packet(rf, src64=src) for rf in rfs)
    assert xbee.receive_packets([]) == b""
