"""`rfv firmware build|size|flash`: the NUCLEO-F767ZI firmware (firmware/, docs/firmware.md).

  rfv firmware build          ARM build with CMake (build/arm: .elf .bin .hex .map, size report)
  rfv firmware build --pio    the same sources through PlatformIO's offline environment
  rfv firmware build --host   the host library build/host/librfv_core.so and the unit tests
  rfv firmware size           flash/RAM against the budgets and the worst-case stack
  rfv firmware flash          writes the .bin with st-flash, openocd or PlatformIO (first found)
                              and verifies it (st-flash: read back and compared; openocd: verify)
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from rfv.errors import RfvError


def register(subparsers) -> None:
    p = subparsers.add_parser("firmware", help="build, size and flash the STM32F767 firmware",
                              description=__doc__, formatter_class=__import__("argparse").RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="action", metavar="ACTION")
    b = sub.add_parser("build", help="build the firmware (ARM by default)")
    g = b.add_mutually_exclusive_group()
    g.add_argument("--pio", action="store_true", help="build with PlatformIO's offline environment")
    g.add_argument("--host", action="store_true", help="build the host library and unit tests")
    b.add_argument("-j", "--jobs", type=int, default=2, help="parallel jobs (default 2)")
    s = sub.add_parser("size", help="flash/RAM budgets and worst-case stack of the ARM build")
    s.add_argument("--elf", type=Path, help="ELF to measure (default: build/arm/rfv_nucleo_f767zi.elf, built if missing)")
    f = sub.add_parser("flash", help="flash the ARM build to a connected NUCLEO-F767ZI")
    f.add_argument("--tool", choices=["st-flash", "openocd", "pio"], help="flashing tool (default: first available)")
    from rfv.cli._emulate import add_cli as add_emulate
    add_emulate(sub)
    p.set_defaults(func=run)


def _build(args) -> int:
    if args.host:
        from rfv.firmware.build import HOST_BUILD, build_host, build_lock
        with build_lock():
            build_host(jobs=args.jobs)
        print(f"host library: {HOST_BUILD / 'librfv_core.so'}")
        print(f"unit tests:   {HOST_BUILD / 'rfv_core_tests'} (ctest --test-dir {HOST_BUILD})")
        return 0
    if args.pio:
        from rfv.firmware.pio import build_offline
        elf = build_offline()
        print(f"PlatformIO (offline) build: {elf}")
        _print_size(elf, stack=False)
        return 0
    from rfv.firmware.arm import build_arm
    elf = build_arm(jobs=args.jobs)
    for ext in (".elf", ".bin", ".hex", ".map"):
        print(f"  {elf.with_suffix(ext)}")
    return _print_size(elf, stack=True)


def _print_size(elf: Path, stack: bool) -> int:
    from rfv.firmware.arm import size_report, stack_report
    rep = size_report(elf)
    for line in rep.lines():
        print(line)
    if stack:
        for line in stack_report(elf.parent).lines():
            print(line)
    if not rep.ok:
        print("over budget")
        return 1
    return 0


def _size(args) -> int:
    from rfv.firmware.arm import ARM_BUILD, FW_NAME, build_arm
    elf = args.elf or ARM_BUILD / f"{FW_NAME}.elf"
    if args.elf is None and not elf.exists():
        elf = build_arm()
    if not elf.exists():
        raise RfvError(f"no such ELF file: {elf}")
    return _print_size(elf, stack=elf.parent == ARM_BUILD)


def _pio_upload_available() -> bool:
    return shutil.which("pio") is not None and (Path.home() / ".platformio" / "platforms" / "ststm32").is_dir()


# Debian package of each flashing tool (scripts/setup.sh does not install them: a user with a
# board chooses; docs/bringup.md).
TOOL_PACKAGES = {"st-flash": "stlink-tools", "openocd": "openocd", "pio": "PlatformIO (pip install platformio)"}
FLASH_BASE = 0x08000000


def _no_tool_message(missing: str | None = None) -> str:
    from rfv.firmware.arm import ARM_BUILD, FW_NAME

    head = f"{missing} is not installed (Debian package {TOOL_PACKAGES[missing]})" if missing else \
        "no flashing tool found"
    return (f"{head}: install st-flash (sudo apt install stlink-tools) or openocd (sudo apt install "
            f"openocd), or copy {ARM_BUILD / (FW_NAME + '.bin')} to the NUCLEO's USB drive "
            "(NODE_F767ZI) as the fallback (docs/bringup.md)")


def _verify_st_flash(binary: Path) -> None:
    """Reads the flash back with st-flash and compares it with the image written."""
    import tempfile

    data = binary.read_bytes()
    with tempfile.TemporaryDirectory() as tmp:
        back = Path(tmp) / "readback.bin"
        cmd = ["st-flash", "read", str(back), hex(FLASH_BASE), str(len(data))]
        print(" ".join(cmd))
        proc = subprocess.run(cmd)
        if proc.returncode != 0 or not back.exists():
            raise RfvError(f"verify: st-flash read failed with exit status {proc.returncode}")
        got = back.read_bytes()
    if got != data:
        diff = next((i for i, (a, b) in enumerate(zip(got, data)) if a != b), min(len(got), len(data)))
        raise RfvError(f"verify failed: flash differs from {binary.name} at 0x{FLASH_BASE + diff:08X} "
                       "(write it again; if it persists, the flash may be read-protected: "
                       "st-flash erase, or STM32CubeProgrammer to clear RDP)")
    print(f"verified: {len(data)} bytes at 0x{FLASH_BASE:08X} match {binary.name}")


def _flash(args) -> int:
    from rfv.firmware.arm import ARM_BUILD, FW_NAME, flash_tools
    tools = dict(flash_tools())
    if _pio_upload_available():
        from rfv.firmware.build import REPO
        tools["pio"] = ["pio", "run", "-d", str(REPO), "-e", "nucleo_f767zi", "-t", "upload"]
    if args.tool and args.tool not in tools:
        raise RfvError(_no_tool_message(args.tool))
    if not tools:
        raise RfvError(_no_tool_message())
    name = args.tool or next(iter(tools))
    elf = ARM_BUILD / f"{FW_NAME}.elf"
    if name != "pio" and not elf.exists():
        raise RfvError(f"{elf} does not exist: run `rfv firmware build` first")
    cmd = [c.format(bin=elf.with_suffix(".bin"), elf=elf) for c in tools[name]]
    print(" ".join(cmd))
    proc = subprocess.run(cmd)
    if proc.returncode != 0:
        raise RfvError(f"{name} failed with exit status {proc.returncode}")
    if name == "st-flash":
        _verify_st_flash(elf.with_suffix(".bin"))
    elif name == "openocd":
        print("verified by openocd (program ... verify)")
    return 0


def run(args) -> int:
    action = getattr(args, "action", None)
    if action == "build":
        return _build(args)
    if action == "size":
        return _size(args)
    if action == "flash":
        return _flash(args)
    raise RfvError("say what to do: build, size or flash (rfv firmware --help)")
