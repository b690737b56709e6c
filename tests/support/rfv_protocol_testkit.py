"""Helpers of the protocol tests: building the native C++ tools, frame builders.

(In tests/support, which pytest puts on its pythonpath.)
"""

from __future__ import annotations

import fcntl
import math
import random
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from rfv.protocol import codec
from rfv.protocol import generated as g

ROOT = Path(__file__).resolve().parents[2]
CPP = ROOT / "protocol" / "cpp"
BUILD = ROOT / "build" / "protocol"
CXXFLAGS = ["-std=c++17", "-O1", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion",
            "-Wshadow", f"-I{CPP}"]


def build_tool(name: str) -> Path:
    """Build protocol/cpp/tools/NAME.cpp natively with g++ into build/protocol/ (if stale)."""
    if shutil.which("g++") is None:
        pytest.fail("g++ is missing: run scripts/setup.sh")
    BUILD.mkdir(parents=True, exist_ok=True)
    out = BUILD / name
    sources = [CPP / "tools" / f"{name}.cpp", CPP / "rfv_frame.cpp"]
    deps = sources + [CPP / "rfv_frame.hpp", CPP / "rfv_protocol.hpp", CPP / "rfv_runtime.hpp",
                      CPP / "rfv_batch.hpp"]
    with open(BUILD / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not out.exists() or out.stat().st_mtime < max(p.stat().st_mtime for p in deps):
            tmp = out.with_suffix(".tmp")
            subprocess.run(["g++", *CXXFLAGS, *map(str, sources), "-o", str(tmp)], check=True,
                           capture_output=True, text=True)
            tmp.replace(out)
    return out


def telemetry_fields(k: int, rng: random.Random | None = None) -> dict:
    """Physical values of a plausible telemetry sample number k (SI, radians)."""
    r = rng.random() if rng else 0.5
    t = 0.002 * k
    return dict(t_board=t, flags=3, gamma=0.02 * math.sin(t), sigma=0.3 + 4 * t, alpha=0.4 * math.sin(9 * t),
                theta1=-50 * t, theta2=-40 * t, wx=3.7 * math.cos(9 * t), wy=r, wz=4.0, sigma_dot=4.0,
                alpha_dot=3.7 * math.cos(9 * t), yF_dot=1.2, sigma_dot_odom=4.0 - r)


def status_fields(uptime: float = 1.0) -> dict:
    return dict(uptime=uptime, fw_major=1, fw_minor=0, fw_patch=2, protocol_version=g.PROTOCOL_VERSION,
                config_hash=0x12345678, ins_state=1, streaming=1, cpu_load=0.25, cpu_load_max=0.5,
                ins_crc_errors=1, ins_stale=2, encoder_glitches=3, host_rx_errors=4, tx_drops=5,
                saturations=6, ins_config_retries=7)


def stream_of(n: int, seq0: int = 0, status_every: int = 50) -> tuple[bytes, list[bytes]]:
    """A plain stream of n frames (telemetry with a Status every `status_every`)."""
    frames = []
    for k in range(n):
        seq = (seq0 + k) & 0xFF
        if status_every and k % status_every == status_every - 1:
            frames.append(codec.encode_frame("Status", seq, **status_fields(k * 0.002)))
        else:
            frames.append(codec.encode_frame("Telemetry", seq, **telemetry_fields(k)))
    return b"".join(frames), frames


def damaged(seed: int, n: int = 400) -> bytes:
    """A plain stream of n frames with garbage, truncated, corrupted and lost frames (seeded)."""
    rng = random.Random(seed)
    _, frames = stream_of(n)
    out = bytearray()
    for f in frames:
        r = rng.random()
        if r < 0.05:
            out += bytes(rng.randrange(256) for _ in range(rng.randint(1, 50)))
        elif r < 0.08:
            out += f[: rng.randint(1, len(f) - 1)]
            continue
        elif r < 0.11:
            f = bytearray(f)
            f[rng.randrange(len(f))] ^= 1 << rng.randrange(8)
        elif r < 0.13:
            continue
        out += f
    return bytes(out)


def rebooting(seed: int, n: int = 600, damage: bool = True) -> tuple[bytes, int]:
    """A plain stream of n frames from a board that resets a few times (seeded): after a reset
    seq and t_board restart at 0 and the first Telemetry frame is flagged streaming_restarted
    (the very first frame too: the capture starts at a boot); a Status now and then; with
    `damage` also lost, corrupted and truncated frames. Returns (bytes, number of restarts)."""
    rng = random.Random(seed)
    restart_flag = 1 << g.BITS["TelemetryFlags"]["streaming_restarted"]
    out = bytearray()
    seq = k = 0
    first = True
    restarts = 0
    for _ in range(n):
        if rng.random() < 0.01:  # reset: the half-sent frame is lost, seq and clock restart
            out += codec.encode_frame("Telemetry", seq, **telemetry_fields(k))[: rng.randint(1, 31)]
            seq = k = 0
            first = True
            restarts += 1
        if not first and rng.random() < 0.03:
            f = codec.encode_frame("Status", seq, **status_fields(k * 0.002))
        else:
            fields = telemetry_fields(k, rng)
            if first:
                fields["flags"] |= restart_flag
                first = False
            f = codec.encode_frame("Telemetry", seq, **fields)
        seq = (seq + 1) & 0xFF
        k += 1
        r = rng.random() if damage else 1.0
        if r < 0.02:
            continue  # lost
        if r < 0.04:
            f = bytearray(f)
            f[4 + rng.randrange(len(f) - 4)] ^= 1 << rng.randrange(8)
        elif r < 0.05:
            out += bytes(rng.randrange(256) for _ in range(rng.randint(1, 20)))
        out += f
    return bytes(out), restarts


def parse_cpp_lines(text: str):
    frames, counts = [], None
    for line in text.splitlines():
        parts = line.split(",")
        if parts[0] == "counts":
            counts = {k: int(v) for k, v in (p.split("=") for p in parts[1:])}
            continue
        fields = {}
        for p in parts[2:]:
            k, v = p.split("=")
            fields[k] = float(v) if any(c in v for c in ".en") else int(v)
        frames.append((parts[0], int(parts[1]), fields))
    return frames, counts


def random_values(spec, rng, n):
    """n value sets for a message: in range, beyond it, at the edges, exact ties, NaN, inf."""
    out = []
    for _ in range(n):
        vals = {}
        for f in spec.fields:
            if f.type == "f32":
                vals[f.name] = float(rng.choice([rng.normal() * 10.0 ** rng.integers(-6, 6), 0.0, 1e39]))
            elif f.scale is None:
                vals[f.name] = int(rng.integers(f.raw_min, f.raw_max + 1))
            else:
                lo, hi = f.raw_min * f.scale, f.raw_max * f.scale
                kind = rng.integers(0, 8)
                if kind == 0:
                    v = float(rng.integers(f.raw_min, f.raw_max) + 0.5) * f.scale  # ties (exact when scale is 2^-k)
                elif kind == 1:
                    v = float(rng.choice([lo, hi, lo - f.scale / 2, hi + f.scale / 2, hi + f.scale]))
                elif kind == 2:
                    v = float(rng.choice([np.nan, np.inf, -np.inf]))
                elif kind == 3:
                    v = float(rng.normal() * 10.0 ** rng.integers(0, 9))  # far out (wraps or saturates)
                else:
                    v = float(rng.uniform(lo, hi))
                vals[f.name] = v
        out.append(vals)
    return out
