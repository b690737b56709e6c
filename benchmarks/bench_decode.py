"""Benchmark: decoding one hour at 500 Hz (1.8 million frames: telemetry with a Status frame
every second) with the vectorised bulk path (rfv.protocol.bulk.decode_bytes: every CRC
checked, table built) against a per-frame construct parse (a construct Struct of the whole
frame with a Checksum field, one frame at a time), both in this run.

    python3 -m pytest benchmarks/bench_decode.py -m slow -s

Prints both rates (best of 3 runs each: the machine is shared) and their ratio; target: the
bulk path at least 2 million frames/s. The per-frame parse is timed on a subset (it would take
minutes) and its rate extrapolated; the stream decoder's rate (live path) is printed too.
"""

from __future__ import annotations

import time

import construct as cs
import numpy as np
import pytest

from rfv.protocol import bulk, codec
from rfv.protocol import generated as g
from rfv.protocol.payload import STRUCTS
from rfv.protocol.crc import CRC_TABLE, crc16
from rfv.protocol.stream import StreamDecoder

FRAMES = 1_800_000
STATUS_EVERY = 500  # one Status frame per second at 500 Hz
SUBSET = 20_000
REPEAT = 3


def capture() -> bytes:
    """1.8 M frames, built vectorised: a smooth motion quantised to the wire types."""
    n_status = FRAMES // STATUS_EVERY
    n_tel = FRAMES - n_status
    tel = g.MESSAGES["Telemetry"]
    k = np.arange(n_tel)
    t = k * 0.002
    payload = np.zeros(n_tel, dtype=bulk.payload_dtype(tel))
    payload["t_board"] = np.round(t / 1e-4).astype(np.int64) % 65536
    payload["flags"] = 3
    payload["gamma"] = np.round(0.05 * np.sin(t) * 256).astype(np.int8)
    ang = 2 * np.pi / 65536
    for name, rate in (("sigma", 0.7), ("alpha", 0.0), ("theta1", -12.0), ("theta2", -11.0)):
        x = rate * t + (0.3 * np.sin(2 * t) if name == "alpha" else 0)
        payload[name] = ((np.round(x / ang).astype(np.int64) + 32768) % 65536 - 32768).astype(np.int16)
    for name, amp in (("wx", 1.0), ("wy", 0.5), ("wz", 0.7), ("sigma_dot", 0.7), ("alpha_dot", 0.6),
                      ("sigma_dot_odom", 0.7)):
        payload[name] = np.round(amp * np.cos(3 * t) / 1e-3).astype(np.int16)
    payload["yF_dot"] = np.round(1.2 * np.ones(n_tel) / 2.5e-4).astype(np.int16)
    # frame order: after every 499 telemetry frames one Status frame
    is_status = (np.arange(FRAMES) % STATUS_EVERY) == STATUS_EVERY - 1
    seq = (np.arange(FRAMES) & 0xFF).astype(np.uint8)
    rows = np.zeros((n_tel, tel.frame_size), dtype=np.uint8)
    rows[:, 0] = g.SYNC
    rows[:, 1] = tel.payload_size
    rows[:, 2] = tel.id
    rows[:, 3] = seq[~is_status]
    rows[:, 4:4 + tel.payload_size] = payload.view(np.uint8).reshape(n_tel, tel.payload_size)
    crc = np.full(n_tel, 0xFFFF, dtype=np.uint16)
    for c in range(1, 4 + tel.payload_size):
        crc = (crc << 8) ^ CRC_TABLE[(crc >> 8) ^ rows[:, c]]
    rows[:, -2] = crc & 0xFF
    rows[:, -1] = crc >> 8
    status = [codec.encode_frame("Status", int(s), uptime=i, fw_major=1, fw_minor=0, fw_patch=0,
                                 protocol_version=1, config_hash=1, ins_state=1, streaming=1,
                                 cpu_load=0.2, cpu_load_max=0.3, ins_crc_errors=0, ins_stale=0,
                                 encoder_glitches=0, host_rx_errors=0, tx_drops=0, saturations=0,
                                 ins_config_retries=0)
              for i, s in enumerate(seq[is_status])]
    out = bytearray()
    per = STATUS_EVERY - 1
    for i, sf in enumerate(status):
        out += rows[i * per:(i + 1) * per].tobytes()
        out += sf
    out += rows[n_status * per:].tobytes()
    data = bytes(out)
    # the capture is right: spot-check frames with the standard-library CRC and the codec
    for i in (0, 1234, n_tel - 1):
        assert crc16(rows[i, 1:-2].tobytes()) == int(crc[i])
    return data


def construct_frame_parser() -> cs.Construct:
    """The per-frame construct parse: sync, header, payload by id, CRC checked by construct."""
    payloads = {m.id: STRUCTS[m.name] for m in g.MESSAGES.values()}
    return cs.Struct(
        "sync" / cs.Const(bytes([g.SYNC])),
        "body" / cs.RawCopy(cs.Struct(
            "len" / cs.Int8ul,
            "msg_id" / cs.Int8ul,
            "seq" / cs.Int8ul,
            "payload" / cs.Switch(cs.this.msg_id, payloads, default=cs.Bytes(cs.this.len)),
        )),
        "crc" / cs.Checksum(cs.Int16ul, lambda data: crc16(data), cs.this.body.data),
    )


@pytest.mark.slow
def test_bench_decode():
    t0 = time.perf_counter()
    data = capture()
    print(f"\ncapture: {FRAMES} frames, {len(data) / 1e6:.1f} MB, built in {time.perf_counter() - t0:.1f} s")

    bulk.decode_bytes(data[:100_000])  # warm-up
    times = []
    for _ in range(REPEAT):  # best of REPEAT: the machine is shared
        t0 = time.perf_counter()
        r = bulk.decode_bytes(data)
        times.append(time.perf_counter() - t0)
    t_bulk = min(times)
    assert r.frames == FRAMES and r.crc_failures == 0 and r.seq_gaps == 0 and r.bytes_discarded == 0
    assert len(r.telemetry) == FRAMES - FRAMES // STATUS_EVERY and len(r.status) == FRAMES // STATUS_EVERY
    rate_bulk = FRAMES / t_bulk

    parser = construct_frame_parser()
    sizes = {m.id: m.frame_size for m in g.MESSAGES.values()}
    t_construct = float("inf")
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        pos, n = 0, 0
        while n < SUBSET:
            c = parser.parse(data[pos:pos + sizes[data[pos + 2]]])
            pos += c.body.value.len + 6
            n += 1
        t_construct = min(t_construct, time.perf_counter() - t0)
    rate_construct = SUBSET / t_construct

    dec = StreamDecoder(mode="plain")
    chunk = data[:SUBSET * 32]
    t0 = time.perf_counter()
    frames = []
    for i in range(0, len(chunk), 4096):
        frames += dec.feed(chunk[i:i + 4096])
    t_stream = time.perf_counter() - t0
    rate_stream = len(frames) / t_stream

    print(f"bulk path (CRC checked, table built): {rate_bulk / 1e6:.2f} M frames/s "
          f"(best of {REPEAT}: {t_bulk:.2f} s for {FRAMES} frames, all runs "
          + ", ".join(f"{t:.2f}" for t in times) + " s; target >= 2 M frames/s)")
    print(f"per-frame construct parse: {rate_construct / 1e3:.1f} k frames/s (timed on {SUBSET} frames, "
          f"extrapolated: {FRAMES / rate_construct:.0f} s for {FRAMES})")
    print(f"ratio bulk / construct: {rate_bulk / rate_construct:.0f}x")
    print(f"stream decoder (live path, construct-compiled payloads): {rate_stream / 1e3:.1f} k frames/s "
          f"({rate_stream / 500:.0f}x the 500 Hz stream)")
