"""ARM build (Debian arm-none-eabi via CMake): outputs, budgets, worst-case stack."""

import pytest

from rfv.firmware.arm import (ARM_BUILD, FLASH_BUDGET, FW_NAME, RAM_BUDGET, build_arm,
                              map_memory_usage, size_report, stack_report)


@pytest.fixture(scope="module")
def elf():
    return build_arm()


def test_outputs_exist(elf):
    for ext in (".elf", ".bin", ".hex", ".map"):
        p = elf.with_suffix(ext)
        assert p.exists() and p.stat().st_size > 0, p
    assert (ARM_BUILD / "size.txt").read_text().count(".text") == 1
    # the raw image starts with the vector table: initial SP at the top of the 128 KB DTCM and a
    # Thumb reset vector inside the flash
    raw = elf.with_suffix(".bin").read_bytes()
    sp = int.from_bytes(raw[0:4], "little")
    reset = int.from_bytes(raw[4:8], "little")
    assert sp == 0x20020000
    assert 0x08000000 <= reset < 0x08000000 + len(raw) and reset & 1
    hexfile = elf.with_suffix(".hex").read_text().splitlines()
    assert hexfile[0].startswith(":02000004") and hexfile[-1] == ":00000001FF"


def test_budgets(elf, capsys):
    rep = size_report(elf)
    with capsys.disabled():
        print("\n" + "\n".join(rep.lines()))
    assert 4096 < rep.flash <= FLASH_BUDGET
    assert 1024 < rep.ram <= RAM_BUDGET
    # the linker map agrees with arm-none-eabi-size
    m = map_memory_usage(ARM_BUILD / f"{FW_NAME}.map")
    assert m[".text"] == rep.sections[".text"]
    assert m[".bss"] == rep.sections[".bss"]
    # the .bin holds exactly what is loaded into flash
    assert elf.with_suffix(".bin").stat().st_size == rep.flash


def test_worst_case_stack_reported(elf, capsys):
    rep = stack_report(ARM_BUILD)
    with capsys.disabled():
        print("\n" + "\n".join(rep.lines()))
    assert rep.main_path[0] == "int main()"
    assert any("Core::tick" in f for f in rep.main_path)
    assert rep.worst_main >= max(v for v, _ in rep.largest_frames)
    assert not rep.dynamic, "no variable-length stack frames"
    # stays inside the 8 KB the linker script reserves for the stack
    assert 256 < rep.total < 8192
