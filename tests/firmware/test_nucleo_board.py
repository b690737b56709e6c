"""The NUCLEO-F767ZI image checked where a host test can reach it: the ELF the ARM build
produced (vector table, sections, attributes, the order of the boot) and the PlatformIO
environments' FPU flags. Each test names the board defect it guards against; what only a real
board can show (the clock fallback, the EXTI timing on a scope, D-cache coherency) is listed
in docs/bringup.md."""

import configparser
import re
import subprocess

import pytest

from rfv.firmware.arm import build_arm
from rfv.firmware.build import REPO

DTCM = (0x20000000, 0x20020000)


@pytest.fixture(scope="module")
def elf():
    return build_arm()


def _symbols(elf) -> dict:
    out = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    syms = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            syms[parts[2]] = int(parts[0], 16)
    return syms


def _demangled(elf) -> dict:
    out = subprocess.run(["arm-none-eabi-nm", "-C", str(elf)], capture_output=True, text=True, check=True).stdout
    return {line.split(maxsplit=2)[2]: int(line.split()[0], 16) for line in out.splitlines() if len(line.split()) >= 3}


def test_arm_attributes_are_kept_in_the_elf(elf):
    """The linker script discarded .ARM.attributes, so tools could not see the CPU/FPU ABI."""
    out = subprocess.run(["arm-none-eabi-readelf", "-A", str(elf)], capture_output=True, text=True).stdout
    assert "Tag_CPU_arch: v7E-M" in out
    assert "Tag_FP_arch: FPv5/FP-D16" in out
    assert "Tag_ABI_VFP_args: VFP registers" in out  # hard-float calling convention


def test_stack_and_dma_buffer_in_dtcm(elf):
    """With the D-cache on, a DMA buffer in cached SRAM would send stale bytes; DTCM is not
    cached. The stack was at the top of SRAM2 (0x20080000)."""
    syms = _demangled(elf)
    dma = next(v for k, v in syms.items() if k.endswith("g_dma_buf"))
    assert DTCM[0] <= dma and dma + 512 <= DTCM[1]
    raw = elf.with_suffix(".bin").read_bytes()
    assert int.from_bytes(raw[0:4], "little") == DTCM[1]  # initial SP: top of DTCM
    ld = (REPO / "firmware/boards/nucleo_f767zi/stm32f767zi.ld").read_text()
    assert "ASSERT(_sdma >= ORIGIN(DTCM)" in ld


def test_vector_table_has_fault_and_edge_handlers(elf):
    """Fault handlers spun in Default_Handler and recorded nothing; the edge-timing EXTI lines
    need their vectors."""
    syms = _symbols(elf)
    raw = elf.with_suffix(".bin").read_bytes()
    vec = [int.from_bytes(raw[4 * i:4 * i + 4], "little") & ~1 for i in range(16 + 110)]
    default = syms["Default_Handler"] & ~1
    for exc, name in ((2, "NMI_Handler"), (3, "HardFault_Handler"), (4, "MemManage_Handler"),
                      (5, "BusFault_Handler"), (6, "UsageFault_Handler")):
        assert vec[exc] == syms[name] & ~1 and vec[exc] != default, name
    for irq, name in ((6, "EXTI0_IRQHandler"), (7, "EXTI1_IRQHandler"), (9, "EXTI3_IRQHandler"),
                      (40, "EXTI15_10_IRQHandler")):
        assert vec[16 + irq] == syms[name] & ~1 and vec[16 + irq] != default, name


def _main_listing(elf) -> str:
    return subprocess.run(["arm-none-eabi-objdump", "-d", "-C", "--disassemble=main", str(elf)],
                          capture_output=True, text=True, check=True).stdout


def test_watchdog_starts_before_the_clock_set_up(elf):
    """The HSE-ready wait (no time-out then) ran before the IWDG was started: a board without
    the HSE hung for ever without a reset. main() now starts the IWDG (KR = 0xCCCC) first."""
    text = _main_listing(elf)
    iwdg = text.find("0xcccc")  # the IWDG start key (KR = 0xCCCC)
    clock = text.find("board::clock_init")
    assert iwdg >= 0 and clock >= 0 and iwdg < clock


def test_no_pull_ups_on_the_encoder_pins():
    """The E3 drives 5 V: internal pull-ups on the encoder inputs fought it; they are off."""
    src = (REPO / "firmware/boards/nucleo_f767zi/main.cpp").read_text()
    loop = re.search(r"for \(const board::Pin& p : \{board::kEnc1A, board::kEnc1B, board::kEnc2A, "
                     r"board::kEnc2B\}\) \{(.*?)\}", src, re.S)
    assert loop and "pin_no_pull(p)" in loop.group(1) and "pin_pullup" not in loop.group(1)


def test_platformio_environments_use_the_cmake_fpu_flags():
    """The PlatformIO ststm32 environment built soft-float while CMake builds hard-float."""
    cmake = (REPO / "firmware/cmake/arm-none-eabi.cmake").read_text()
    assert "-mfpu=fpv5-d16 -mfloat-abi=hard" in cmake
    ini = configparser.ConfigParser(interpolation=None)
    ini.read(REPO / "platformio.ini")
    flags = ini["env:nucleo_f767zi"]["build_flags"]
    assert "-mfpu=fpv5-d16" in flags and "-mfloat-abi=hard" in flags
    builder = (REPO / "firmware/platformio/platform-rfv-arm/builder/main.py").read_text()
    assert '"-mfpu=fpv5-d16", "-mfloat-abi=hard"' in builder
