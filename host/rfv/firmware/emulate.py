"""Run the cross-compiled firmware core on QEMU's emulated Cortex-M7 (mps2-an500).

``emulate(tick_file)`` replays a recorded tick file (rfv.firmware.tickfile) on the ARM image
build/arm/rfv_mps2_an500.elf (firmware/boards/mps2_an500: the same core sources and compiler
flags as the STM32F767 image) and returns the radio bytes, the bytes sent to the VN-100 and the
instruction count of every 2 ms cycle. Compare with ``tickfile.replay_host`` (the host build).

QEMU command (one process per run: about 0.1 s for a 1.5 s recording of 750 ticks)::

    qemu-system-arm -M mps2-an500 -cpu cortex-m7 -nodefaults -display none -monitor none
        -semihosting -icount shift=8 -kernel rfv_mps2_an500.elf
        -device loader,file=TICKS,addr=0x60000000,force-raw=on
        [-device loader,addr=0x60FFFFF0,data=...,data-len=4 ...]     (run options)
        -serial file:radio.bin -serial file:cost.bin -serial file:ins.bin -serial file:state.bin

UART0 carries the radio stream, UART1 the cost side channel, UART2 the VN-100 TX bytes, UART3
(optional) the core state after every tick; the exit status comes through semihosting
SYS_EXIT_EXTENDED (exit_status.hpp).

Instruction counts: under ``-icount shift=N`` QEMU advances virtual time by 2^N ns per guest
instruction and the CMSDK timer 0 counts virtual time at 25 MHz (40 ns). shift=0 would give one
count per 40 instructions; shift=8 (256 ns per instruction, 6.4 counts per instruction) makes
every measurement exact to a fraction of an instruction, which tests/emulation checks against
loops of known length. The firmware measures each core call and reports timer counts; this
module turns them into instructions.
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rfv import children
from rfv.errors import RfvError
from rfv.firmware import tickfile
from rfv.firmware.build import BUILD, FIRMWARE, REPO, build_lock

QEMU = "qemu-system-arm"
ICOUNT_SHIFT = 8
TIMER_HZ = 25_000_000  # mps2-an500 peripheral clock of CMSDK timer 0
TICKS_ADDR = 0x60000000
TICKS_CAPACITY = 0x00FFFFF0  # PSRAM 16 MiB minus the run-options block
OPTIONS_ADDR = 0x60FFFFF0
OPTIONS_MAGIC = 0x4F564652  # "RFVO"
MODES = {"recorded": 0, "measured": 1}
FLAG_STATES = 1  # UART3 carries rfv_state after every tick
STM32_CYCLES_PER_PERIOD = 432_000  # STM32F767 at 216 MHz, 2 ms

ARM_BUILD = BUILD / "arm"
TOOLCHAIN = FIRMWARE / "cmake" / "arm-none-eabi.cmake"
IMAGE = ARM_BUILD / "rfv_mps2_an500.elf"
TARGET = "rfv_mps2_an500"
IMAGE_SOURCES = [FIRMWARE / "core", FIRMWARE / "boards" / "hosted", FIRMWARE / "boards" / "mps2_an500",
                 FIRMWARE / "cmake", REPO / "protocol" / "cpp"]
IMAGE_FILES = [FIRMWARE / "CMakeLists.txt", FIRMWARE / "boards" / "nucleo_f767zi" / "board.cmake"]

EXIT_MESSAGES = {
    10: "the image found no tick file at 0x60000000",
    11: "the image does not read this tick-file version",
    12: "the image found the tick file malformed",
    13: "the core rejected the tick file's configuration",
    20: "main() returned",
}

_PREAMBLE = struct.Struct("<4sHHIIII")
CAL_LOOPS = (1000, 3000)  # iterations of the runner's 2-instruction calibration loops
CALL_CLASSES = ("feed", "poll", "tick", "take", "reset")  # order of the per-tick cost record
_TRAILER = struct.Struct("<4sIIIII")


@dataclass
class EmulationResult:
    """One emulated run.

    radio, ins_tx: bytes the core gave to the radio and the VN-100 UARTs.
    tick_instructions[k]: instructions of rfv_core_tick() of tick k.
    cycle_instructions[k]: instructions of every core call from after tick k-1 to the end of
    tick k (feeds, polls, takes, tick): the core's cost of that 2 ms cycle, the number the
    runner passes to rfv_core_cpu_sample in measured mode. per_class[name][k] splits it by call
    class; each class is rounded on its own, so their sum may differ from it by up to 2.
    stack_used / stack_size: bytes of the 64 KiB stack ever touched (painted stack).
    states: with states=True, the rfv_state after every tick (numpy structured array with the
    fields of rfv.firmware.core.State), else None.
    """

    radio: bytes
    ins_tx: bytes
    tick_instructions: np.ndarray
    cycle_instructions: np.ndarray
    ticks: int
    records: int
    stack_used: int
    stack_size: int
    mode: str
    states: np.ndarray | None = None
    calibration: tuple[int, int] = (0, 0)  # instructions measured for the CAL_LOOPS loops
    per_class: dict | None = None  # CALL_CLASSES name -> instructions per cycle (array)

    def cycle_fraction(self, cycles_per_period: int = STM32_CYCLES_PER_PERIOD) -> np.ndarray:
        """Cost of every cycle as a fraction of the STM32F767's cycles per period
        (instructions standing in for cycles, see docs/emulation.md)."""
        return self.cycle_instructions / float(cycles_per_period)


def find_qemu() -> str:
    path = shutil.which(QEMU)
    if path is None:
        raise RfvError(f"{QEMU} is not installed (Debian package qemu-system-arm; run scripts/setup.sh)")
    return path


def _sources() -> list[Path]:
    files = [f for f in IMAGE_FILES if f.exists()]
    for d in IMAGE_SOURCES:
        if d.is_dir():
            files += [p for p in d.rglob("*") if p.is_file()]
    return files


def _stale(image: Path) -> bool:
    if not image.exists():
        return True
    t = image.stat().st_mtime
    return any(p.stat().st_mtime > t for p in _sources())


def _run(cmd: list[str], what: str) -> None:
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-30:])
        raise RfvError(f"{what} failed (exit {proc.returncode}):\n{tail}")


def ensure_image() -> Path:
    """build/arm/rfv_mps2_an500.elf, (re)built with CMake and the ARM toolchain file when
    missing or older than a source; serialised with the host build on build/.lock."""
    if not _stale(IMAGE):
        return IMAGE
    if shutil.which("cmake") is None:
        raise RfvError("cmake is not installed (run scripts/setup.sh)")
    if shutil.which("arm-none-eabi-g++") is None:
        raise RfvError("arm-none-eabi-g++ is not installed (run scripts/setup.sh)")
    if not TOOLCHAIN.exists():
        raise RfvError(f"the ARM toolchain file {TOOLCHAIN.relative_to(REPO)} is missing")
    with build_lock():
        if _stale(IMAGE):
            # (Re)configure every time: a tree configured before the board was added to
            # firmware/CMakeLists.txt would not know the target (about 1 s).
            configure = ["cmake", "-S", str(FIRMWARE), "-B", str(ARM_BUILD)]
            if not (ARM_BUILD / "CMakeCache.txt").exists():
                configure += [f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN}", "-DCMAKE_BUILD_TYPE=Release"]
            _run(configure, "configuring the ARM firmware build")
            _run(["cmake", "--build", str(ARM_BUILD), "--target", TARGET, "-j", "2"],
                 "building the mps2-an500 image")
            if IMAGE.exists():
                os.utime(IMAGE)
    if not IMAGE.exists():
        raise RfvError(f"the ARM build did not produce {IMAGE}")
    return IMAGE


def qemu_command(image: Path, ticks: Path, outdir: Path, mode: str = "recorded",
                 shift: int = ICOUNT_SHIFT, states: bool = False) -> list[str]:
    """The QEMU command line that runs `image` on tick file `ticks`, outputs into `outdir`."""
    if mode not in MODES:
        raise RfvError(f"unknown emulation mode {mode!r} (one of {', '.join(MODES)})")
    cmd = [find_qemu(), "-M", "mps2-an500", "-cpu", "cortex-m7", "-nodefaults",
           "-display", "none", "-monitor", "none", "-semihosting",
           "-icount", f"shift={shift}", "-kernel", str(image),
           "-device", f"loader,file={str(ticks).replace(',', ',,')},addr=0x{TICKS_ADDR:08x},force-raw=on"]
    options = [OPTIONS_MAGIC, MODES[mode], 1 << shift, FLAG_STATES if states else 0]
    for i, word in enumerate(options):
        cmd += ["-device", f"loader,addr=0x{OPTIONS_ADDR + 4 * i:08x},data=0x{word:x},data-len=4"]
    for name in ("radio.bin", "cost.bin", "ins.bin", "state.bin"):
        cmd += ["-serial", f"file:{outdir / name}"]
    return cmd


def counts_to_instructions(counts: np.ndarray, calls: np.ndarray | int, overhead: int,
                           shift: int = ICOUNT_SHIFT) -> np.ndarray:
    """Timer counts of `calls` measurements (each with `overhead` counts of its own) to
    guest instructions: counts x (1e9 / 25 MHz) ns / 2^shift ns per instruction, rounded half
    up in integers exactly as the runner's cycle_instructions() (tick_runner.cpp)."""
    counts = np.asarray(counts, dtype=np.int64)
    bare = counts - np.minimum(counts, np.asarray(calls, dtype=np.int64) * overhead)
    ns = bare * (1_000_000_000 // TIMER_HZ)
    per = 1 << shift
    return (ns + per // 2) // per


def parse_cost_channel(data: bytes, shift: int = ICOUNT_SHIFT):
    """(tick_instructions, cycle_instructions, trailer dict) from the UART1 side channel."""
    if len(data) < _PREAMBLE.size + _TRAILER.size:
        raise RfvError(f"emulation cost channel too short ({len(data)} bytes)")
    magic, version, _, hz, overhead, cal_a, cal_b = _PREAMBLE.unpack_from(data)
    if magic != b"RFVC" or version != 1 or hz != TIMER_HZ:
        raise RfvError("emulation cost channel: bad preamble")
    body = data[_PREAMBLE.size : len(data) - _TRAILER.size]
    dt = np.dtype([(f"{c}_{k}", t) for c in CALL_CLASSES for k, t in (("counts", "<u4"), ("calls", "<u2"))]
                  + [("cycle_instructions", "<u4")])
    if len(body) % dt.itemsize:
        raise RfvError("emulation cost channel: truncated tick records")
    rec = np.frombuffer(body, dtype=dt)
    emagic, ticks, records, stack_used, stack_size, _ns = _TRAILER.unpack_from(data, len(data) - _TRAILER.size)
    if emagic != b"RFVE" or ticks != len(rec):
        raise RfvError("emulation cost channel: bad trailer")
    per_class = {c: counts_to_instructions(rec[f"{c}_counts"], rec[f"{c}_calls"], overhead, shift)
                 for c in CALL_CLASSES}
    tick_i = per_class["tick"]
    total_counts = sum(rec[f"{c}_counts"].astype(np.int64) for c in CALL_CLASSES)
    total_calls = sum(rec[f"{c}_calls"].astype(np.int64) for c in CALL_CLASSES)
    cycle_i = counts_to_instructions(total_counts, total_calls, overhead, shift)
    # The runner computed the same numbers (and, in measured mode, fed them to the core).
    if not np.array_equal(cycle_i, rec["cycle_instructions"].astype(np.int64)):
        raise RfvError("emulation cost channel: the runner's instruction counts disagree with the host's")
    cal = counts_to_instructions(np.array([cal_a, cal_b]), 1, overhead, shift)
    return tick_i, cycle_i, {"ticks": ticks, "records": records, "stack_used": stack_used,
                             "stack_size": stack_size, "overhead_counts": overhead,
                             "calibration": (int(cal[0]), int(cal[1])), "per_class": per_class}


def emulate(ticks: tickfile.TickFile | str | Path, mode: str = "recorded", image: Path | None = None,
            timeout: float = 300.0, states: bool = False) -> EmulationResult:
    """Runs a tick file on the emulated Cortex-M7 and returns what the firmware produced.

    mode "recorded": the recorded CPU samples are replayed (bytes comparable with
    replay_host(ticks)); "measured": the emulated instruction counts are fed as the CPU samples
    (Status.cpu_load then shows the ARM cost; compare with replay_host(ticks,
    cpu_costs=result.cycle_instructions)).
    """
    find_qemu()  # before building anything
    img = Path(image) if image is not None else ensure_image()
    with tempfile.TemporaryDirectory(prefix="rfv-emulate-") as tmp:
        out = Path(tmp)
        if isinstance(ticks, tickfile.TickFile):
            path = tickfile.write(out / "input.ticks", ticks)
        else:
            path = Path(ticks)
            tickfile.read(path)  # one clear error for a bad file, before QEMU sees it
        if path.stat().st_size > TICKS_CAPACITY:
            raise RfvError(f"{path}: {path.stat().st_size} bytes, the emulated board holds at most "
                           f"{TICKS_CAPACITY} (split the recording)")
        cmd = qemu_command(img, path, out, mode, states=states)
        try:
            proc = subprocess.run(cmd, capture_output=True, timeout=timeout, preexec_fn=children.preexec())
        except subprocess.TimeoutExpired:
            raise RfvError(f"the emulation did not finish within {timeout:.0f} s") from None
        status = proc.returncode
        if status != 0:
            what = EXIT_MESSAGES.get(status)
            if what is None and 30 <= status <= 35:
                what = "the core faulted (%s)" % ["NMI", "HardFault", "MemManage", "BusFault",
                                                  "UsageFault", "unexpected exception"][status - 30]
            err = proc.stderr.decode(errors="replace").strip().splitlines()
            raise RfvError(f"emulation failed: {what or f'QEMU exit status {status}'}"
                           + (f" ({err[-1]})" if err and what is None else ""))
        radio = (out / "radio.bin").read_bytes()
        ins_tx = (out / "ins.bin").read_bytes()
        tick_i, cycle_i, info = parse_cost_channel((out / "cost.bin").read_bytes())
        st = state_array((out / "state.bin").read_bytes()) if states else None
        if st is not None and len(st) != info["ticks"]:
            raise RfvError(f"emulation state channel: {len(st)} states for {info['ticks']} ticks")
    return EmulationResult(radio=radio, ins_tx=ins_tx, tick_instructions=tick_i,
                           cycle_instructions=cycle_i, ticks=info["ticks"], records=info["records"],
                           stack_used=info["stack_used"], stack_size=info["stack_size"], mode=mode,
                           states=st, calibration=info["calibration"], per_class=info["per_class"])


def state_dtype() -> np.dtype:
    """numpy dtype of rfv_state (little-endian, as the ctypes mirror State lays it out)."""
    import ctypes

    from rfv.firmware.core import State

    kinds = {ctypes.c_uint64: "<u8", ctypes.c_double: "<f8", ctypes.c_uint32: "<u4",
             ctypes.c_uint16: "<u2", ctypes.c_uint8: "u1"}
    names, formats, offsets = [], [], []
    for name, ctype in State._fields_:
        names.append(name)
        formats.append(kinds[ctype])
        offsets.append(getattr(State, name).offset)
    return np.dtype({"names": names, "formats": formats, "offsets": offsets,
                     "itemsize": ctypes.sizeof(State)})


def state_array(data: bytes) -> np.ndarray:
    dt = state_dtype()
    if len(data) % dt.itemsize:
        raise RfvError("emulation state channel: truncated")
    return np.frombuffer(data, dtype=dt)


# -- profile ------------------------------------------------------------------------------------

def profile(ticks: str | Path, image: Path | None = None, timeout: float = 600.0) -> list[tuple[str, int]]:
    """Instructions executed per function over a whole emulated run, most first.

    From QEMU's translation-block log (``-d exec,nochain,in_asm``): every executed block counts
    its instructions for the function QEMU names from the ELF symbols. Includes the runner's own
    work (main, the UART writes), which the per-cycle counts leave out. The log grows by about
    0.4 MB per tick: keep the tick file short (a few hundred ticks).
    """
    import re
    from collections import Counter

    find_qemu()
    img = Path(image) if image is not None else ensure_image()
    tickfile.read(ticks)
    block = re.compile(r"^0x[0-9a-f]+:")
    trace = re.compile(r"^Trace \d+: (0x[0-9a-f]+) \[[0-9a-f]+/([0-9a-f]+)/[^\]]*\] ?(.*)$")
    with tempfile.TemporaryDirectory(prefix="rfv-profile-") as tmp:
        out = Path(tmp)
        log = out / "exec.log"
        cmd = qemu_command(img, Path(ticks), out) + ["-d", "exec,nochain,in_asm", "-D", str(log)]
        try:
            proc = subprocess.run(cmd, capture_output=True, timeout=timeout, preexec_fn=children.preexec())
        except subprocess.TimeoutExpired:
            raise RfvError(f"the profiled emulation did not finish within {timeout:.0f} s") from None
        if proc.returncode != 0:
            raise RfvError(f"profiled emulation failed: QEMU exit status {proc.returncode}")
        sizes: dict[str, int] = {}
        totals: Counter = Counter()
        pending = None
        with open(log, errors="replace") as fh:
            for line in fh:
                if line.startswith("IN:"):
                    pending = 0
                elif pending is not None and block.match(line):
                    pending += 1
                elif line.startswith("Trace"):
                    m = trace.match(line.rstrip("\n"))
                    if m is None:
                        continue
                    host, pc, sym = m.groups()
                    if pending is not None:  # the block just translated is this one
                        sizes[host] = pending
                        pending = None
                    totals[sym.strip() or f"0x{pc}"] += sizes.get(host, 0)
    return [(_demangle(name), n) for name, n in totals.most_common()]


def _demangle(name: str) -> str:
    tool = shutil.which("arm-none-eabi-c++filt") or shutil.which("c++filt")
    if tool is None or not name.startswith("_Z"):
        return name
    out = subprocess.run([tool, name], capture_output=True, text=True)
    return out.stdout.strip() or name
