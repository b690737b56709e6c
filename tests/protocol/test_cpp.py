"""The C++ runtime: warning-free for host and Cortex-M7, no heap or exceptions, and byte
compatible with the Python side (Python-made frames decoded by the C++ parser)."""

from __future__ import annotations

import random
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from rfv.protocol import codec, xbee
from rfv.protocol import generated as g
from rfv.protocol.stream import decode_all

from rfv_protocol_testkit import (CPP, CXXFLAGS, ROOT, damaged, parse_cpp_lines, random_values, rebooting,
                                  status_fields, telemetry_fields)

ARM = ["arm-none-eabi-g++", "-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard", "-mthumb",
       "-fno-exceptions", "-fno-rtti", "-Os"]
# beyond the firmware's own -Wall -Wextra -Werror -Wshadow: the runtime is clean under these too
STRICT = ["-Wdouble-promotion", "-Wsign-conversion", "-Wold-style-cast", "-Wuseless-cast", "-Wcast-align"]
USE_ALL = r"""
#include "rfv_batch.hpp"
#include "rfv_frame.hpp"
using namespace rfv::proto;
// Instantiates every template of the runtime so that all of it is compiled and checked.
std::size_t use_all(uint8_t* out, std::size_t cap, const uint8_t* in, std::size_t n) {
  Telemetry t; Status s; Command c; Ack a; Config k;
  std::size_t w = write_message(t, 1, out, cap) + write_message(s, 2, out, cap) +
                  write_message(c, 3, out, cap) + write_message(a, 4, out, cap) +
                  write_message(k, 5, out, cap);
  FrameParser p;
  for (std::size_t i = 0; i < n; ++i) {
    if (p.push(in[i])) {
      do {
        if (p.decode_as(&t) || p.decode_as(&s) || p.decode_as(&c) || p.decode_as(&a) || p.decode_as(&k)) ++w;
      } while (p.next());
    }
  }
  XbeeTxOptions o; o.escaped = true;
  XbeePacker pk(o);
  pk.add(in, n < 32 ? n : 32);
  TelemetryBatchEncoder be(100);
  be.add(t, 0);
  be.add(t, 1, 1);
  w += be.finish(7, out, cap);
  decode_batch<TelemetryBatchLayout>(in, n, [&w](uint32_t, uint32_t, const Telemetry&) { ++w; });
  return w + pk.flush(out, cap);
}
"""


@pytest.mark.parametrize("compiler", ["g++", "arm"])
def test_runtime_compiles_warning_free_without_heap_or_exceptions(tmp_path, compiler):
    (tmp_path / "use_all.cpp").write_text(USE_ALL)
    cmd = ARM if compiler == "arm" else ["g++", "-fno-exceptions", "-fno-rtti", "-O2"]
    if shutil.which(cmd[0]) is None:
        pytest.fail(f"{cmd[0]} is missing: run scripts/setup.sh")
    objs = []
    for src in (CPP / "rfv_frame.cpp", tmp_path / "use_all.cpp"):
        obj = tmp_path / (src.stem + ".o")
        r = subprocess.run([*cmd, *CXXFLAGS, *STRICT, "-c", str(src), "-o", str(obj)],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        objs.append(obj)
    nm = "arm-none-eabi-nm" if compiler == "arm" else "nm"
    undefined = subprocess.run([nm, "-u", "-C", *map(str, objs)], capture_output=True, text=True,
                               check=True).stdout
    for bad in ("operator new", "operator delete", "malloc", "free", "__cxa_throw",
                "__cxa_allocate_exception", "printf"):
        assert bad not in undefined, f"{bad} used by the runtime:\n{undefined}"


def test_cpp_decodes_python_commands_through_garbage(tmp_path, decode_frames_tool):
    rng = random.Random(3)
    stream = bytearray()
    sent = []
    seq = 0
    for code in list(g.CommandCode) * 20:
        arg = rng.randrange(256)
        stream += codec.encode_frame("Command", seq, code=int(code), arg=arg)
        sent.append(("Command", seq, {"code": int(code), "arg": arg}))
        seq = (seq + 1 + (rng.random() < 0.1)) & 0xFF  # a few lost commands
        if rng.random() < 0.3:  # garbage, sometimes a false sync byte
            stream += bytes(rng.randrange(256) for _ in range(rng.randint(1, 10))) + b"\xa5\x02\x10"
    path = tmp_path / "commands.bin"
    path.write_bytes(bytes(stream))
    out = subprocess.run([str(decode_frames_tool), str(path)], capture_output=True, text=True, check=True)
    frames, counts = parse_cpp_lines(out.stdout)
    assert frames == sent
    py_frames, dec = decode_all(bytes(stream), mode="plain")
    assert [(f.name, f.seq, f.fields) for f in py_frames] == sent
    assert counts == {"frames": dec.frames, "crc_failures": dec.crc_failures,
                      "seq_gaps": dec.seq_gaps, "bytes_discarded": dec.bytes_discarded,
                      "restarts": dec.restarts}
    assert counts["seq_gaps"] > 0 and counts["crc_failures"] > 0


def test_cpp_decodes_python_encoded_messages_exactly(tmp_path, decode_frames_tool):
    """Every message type, Python-encoded, decodes in C++ to the values Python decodes."""
    frames = [codec.encode_frame("Telemetry", k, **telemetry_fields(k)) for k in range(0, 300, 7)]
    frames.append(codec.encode_frame("Status", 9, **status_fields(4e6)))  # uptime saturates
    frames.append(codec.encode_frame("Ack", 10, code=4, cmd_seq=200, result=2))
    cfg = {f.name: 0.5 + i for i, f in enumerate(g.MESSAGES["Config"].fields) if f.type == "f32"}
    cfg.update(config_hash=0xCAFEF00D, enc_cpr=2048, enc1_dir=1, enc2_dir=-1, ins_baud=921600,
               radio_baud=230400, xbee_mode=1, ins_rate_div=4, period=0.002)
    frames.append(codec.encode_frame("Config", 11, **cfg))
    path = tmp_path / "all.bin"
    path.write_bytes(b"".join(frames))
    out = subprocess.run([str(decode_frames_tool), str(path)], capture_output=True, text=True, check=True)
    cpp, _ = parse_cpp_lines(out.stdout)
    py, _ = decode_all(path.read_bytes())
    assert len(cpp) == len(frames) == len(py)
    for (name, seq, fields), f in zip(cpp, py):
        assert (name, seq) == (f.name, f.seq)
        assert fields == pytest.approx(f.fields, rel=0, abs=0)


@pytest.mark.parametrize("name, escaped", [("xbee_tx", False), ("xbee_tx_escaped", True)])
def test_python_transmit_requests_equal_the_cpp_packer(name, escaped):
    """The C++ XbeePacker's 0x10 requests (golden vector) rebuilt by Python byte for byte."""
    data = (ROOT / "protocol" / "vectors" / f"{name}.bin").read_bytes()
    parser = xbee.ApiFrameParser(escaped=escaped)
    frames = parser.feed(data) + parser.finish()
    assert parser.bytes_discarded == 0 and all(f.frame_type == 0x10 for f in frames)
    rebuilt = b"".join(xbee.transmit_request(f.rf_data, dest64=0x0013A20040B5C6D7, escaped=escaped)
                       for f in frames)
    assert rebuilt == data
    sizes = [len(f.rf_data) for f in frames]
    assert max(sizes) <= 84  # a Zigbee unicast without fragmentation
    assert sizes.count(64) >= 190  # two telemetry frames packed per request
    # API mode 2: no raw 0x7E, XON or XOFF inside a frame; without escaping there are some
    raw_special = sum(data[f.offset + 1:f.end].count(b) for f in frames for b in (b"\x7e", b"\x11", b"\x13"))
    assert (raw_special == 0) == escaped


def test_cpp_and_python_encoders_give_the_same_bytes(tmp_path, encode_frames_tool):
    rng = np.random.default_rng(2024)
    lines, frames = [], []
    for name, n in (("Telemetry", 3000), ("Status", 300), ("Config", 200), ("Command", 50), ("Ack", 50)):
        spec = g.MESSAGES[name]
        for k, vals in enumerate(random_values(spec, rng, n)):
            seq = k & 0xFF
            lines.append(f"{name} {seq} " + " ".join(f"{key}={val!r}" for key, val in vals.items()))
            frames.append(codec.encode_frame(name, seq, **vals))
    src = tmp_path / "values.txt"
    src.write_text("\n".join(lines) + "\n")
    out = tmp_path / "cpp.bin"
    subprocess.run([str(encode_frames_tool), str(src), str(out)], check=True)
    cpp = out.read_bytes()
    assert len(cpp) == sum(map(len, frames))
    pos = 0
    for line, f in zip(lines, frames):
        assert cpp[pos:pos + len(f)] == f, line
        pos += len(f)


@pytest.mark.parametrize("seed", range(8))
def test_cpp_parser_resynchronises_exactly_like_python(tmp_path, decode_frames_tool, seed):
    """Damaged streams (garbage, truncated, corrupted, lost frames): the C++ FrameParser yields
    the same frames with the same values and the same counters as the Python decoder."""
    data = damaged(100 + seed, n=300)
    path = tmp_path / "damaged.bin"
    path.write_bytes(data)
    out = subprocess.run([str(decode_frames_tool), str(path)], capture_output=True, text=True, check=True)
    cpp, counts = parse_cpp_lines(out.stdout)
    py, dec = decode_all(data, mode="plain")
    assert [(n, s) for n, s, _ in cpp] == [(f.name, f.seq) for f in py]
    assert all(fields == f.fields for (_, _, fields), f in zip(cpp, py))
    assert counts == {"frames": dec.frames, "crc_failures": dec.crc_failures,
                      "seq_gaps": dec.seq_gaps, "bytes_discarded": dec.bytes_discarded,
                      "restarts": dec.restarts}
    assert dec.crc_failures > 0 and dec.seq_gaps > 0


def test_cpp_parser_can_accept_commands_only(tmp_path, decode_frames_tool):
    """The firmware's command parser ignores board-to-host frames (an echo) as garbage."""
    cmd = codec.encode_frame("Command", 7, code=3, arg=0)
    tel = codec.encode_frame("Telemetry", 8, **telemetry_fields(8))
    path = tmp_path / "mixed.bin"
    path.write_bytes(tel + cmd + tel + codec.encode_frame("Command", 9, code=1, arg=0))
    out = subprocess.run([str(decode_frames_tool), "--to-board", str(path)], capture_output=True,
                         text=True, check=True)
    frames, counts = parse_cpp_lines(out.stdout)
    assert [(n, s) for n, s, _ in frames] == [("Command", 7), ("Command", 9)]
    assert counts == {"frames": 2, "crc_failures": 0, "seq_gaps": 1, "bytes_discarded": 64, "restarts": 0}
    out = subprocess.run([str(decode_frames_tool), str(path)], capture_output=True, text=True, check=True)
    assert len(parse_cpp_lines(out.stdout)[0]) == 4


@pytest.mark.parametrize("seed", range(3))
def test_cpp_parser_counts_board_restarts_like_python(tmp_path, decode_frames_tool, seed):
    """A board that resets mid-stream (streaming_restarted, seq restart), damaged: the C++
    FrameParser counts the same restarts and lost frames as the Python decoder."""
    data, resets = rebooting(seed)
    path = tmp_path / "rebooting.bin"
    path.write_bytes(data)
    out = subprocess.run([str(decode_frames_tool), str(path)], capture_output=True, text=True, check=True)
    cpp, counts = parse_cpp_lines(out.stdout)
    py, dec = decode_all(data, mode="plain")
    assert [(n, s) for n, s, _ in cpp] == [(f.name, f.seq) for f in py]
    assert counts == {"frames": dec.frames, "crc_failures": dec.crc_failures,
                      "seq_gaps": dec.seq_gaps, "bytes_discarded": dec.bytes_discarded,
                      "restarts": dec.restarts}
    assert 1 <= dec.restarts <= resets
