"""Real telemetry frames for the host tests (made with rfv.protocol.codec.encode_frame)."""

from __future__ import annotations

import math
import os
import threading
import time

from rfv.protocol import generated as g
from rfv.protocol.codec import decode_payload, encode_frame

PERIOD = 0.002  # s, the 2 ms telemetry period
FRESH = 1 << g.BITS["TelemetryFlags"]["ins_fresh"]
CONTACT = 1 << g.BITS["TelemetryFlags"]["wheel_contact"]


def telemetry_fields(i: int, t0: float = 0.0) -> dict:
    """Physical fields of sample i: smooth motion inside +-pi (no wrap), INS stale every
    50th sample, wheels airborne for samples 300..399 of every 1000."""
    t = t0 + i * PERIOD
    flags = (0 if i % 50 == 49 else FRESH) | (0 if 300 <= i % 1000 < 400 else CONTACT)
    return dict(
        t_board=math.fmod(t, 6.5536), flags=flags, gamma=0.01,
        sigma=1.2 * math.sin(2 * math.pi * 0.3 * t), alpha=0.3 * math.sin(2 * math.pi * 1.1 * t),
        theta1=2.5 * math.sin(2 * math.pi * 0.2 * t), theta2=-2.5 * math.sin(2 * math.pi * 0.21 * t),
        wx=0.5 * math.cos(2 * math.pi * 1.1 * t), wy=0.02 * math.sin(t), wz=0.7 * math.cos(t),
        sigma_dot=0.7 * math.cos(t), alpha_dot=0.5 * math.cos(2 * math.pi * 1.1 * t),
        yF_dot=0.8 + 0.1 * math.sin(t), sigma_dot_odom=0.7 * math.cos(t) + 0.01,
    )


def telemetry_frame(i: int, t0: float = 0.0) -> bytes:
    return encode_frame("Telemetry", i % 256, **telemetry_fields(i, t0))


def expected_sample(frame: bytes) -> dict:
    """What a decoder must give for one frame (physical, quantised values)."""
    return decode_payload(frame[2], frame[4:-2])


def status_frame(seq: int, uptime: float) -> bytes:
    return encode_frame("Status", seq, uptime=uptime, fw_major=1, fw_minor=2, fw_patch=3,
                        protocol_version=g.PROTOCOL_VERSION, config_hash=0x12345678,
                        ins_state=1, streaming=1, cpu_load=0.21, cpu_load_max=0.4,
                        ins_crc_errors=0, ins_stale=0, encoder_glitches=0, host_rx_errors=0,
                        tx_drops=0, saturations=0, ins_config_retries=0)


def stream_bytes(n: int, status_every: int | None = None, start: int = 0,
                 seq: int | None = None) -> bytes:
    """Telemetry samples start..start+n-1 with one sequence counter shared by every frame
    (as the board sends; first seq `seq`, default `start`), a Status frame after every
    `status_every` telemetry frames."""
    out = []
    seq = start if seq is None else seq
    for i in range(start, start + n):
        out.append(encode_frame("Telemetry", seq % 256, **telemetry_fields(i)))
        seq += 1
        if status_every and (i + 1) % status_every == 0:
            out.append(status_frame(seq % 256, i * PERIOD))
            seq += 1
    return b"".join(out)


class FrameSender(threading.Thread):
    """Writes telemetry frames i = start, start+1, ... to a file descriptor (pty master) or a
    `send(bytes)` callable at 500 frames/s in bursts of `burst` frames, recording the host
    time at which each frame was handed to the OS in `sent` (list of (t_monotonic, i))."""

    def __init__(self, out, start: int = 0, count: int | None = None, burst: int = 10,
                 rate: float = 500.0):
        super().__init__(daemon=True)
        self.send = (lambda b: os.write(out, b)) if isinstance(out, int) else out
        self.i = start
        self.end = None if count is None else start + count
        self.burst = burst
        self.rate = rate
        self.sent: list[tuple[float, int]] = []
        self.halt = threading.Event()
        self.error: BaseException | None = None

    def run(self) -> None:
        next_t = time.monotonic()
        try:
            while not self.halt.is_set() and (self.end is None or self.i < self.end):
                n = self.burst if self.end is None else min(self.burst, self.end - self.i)
                data = b"".join(telemetry_frame(j) for j in range(self.i, self.i + n))
                self.send(data)
                now = time.monotonic()
                self.sent.extend((now, j) for j in range(self.i, self.i + n))
                self.i += n
                next_t += n / self.rate
                delay = next_t - time.monotonic()
                if delay > 0:
                    self.halt.wait(delay)
        except OSError as exc:
            self.error = exc

    def stop(self) -> None:
        self.halt.set()
        self.join(timeout=5)
