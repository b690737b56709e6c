"""`rfv firmware build|size|flash` from the command line."""

import shutil

from rfv.cli import main


def test_size_prints_budgets(capsys):
    assert main(["firmware", "size"]) == 0
    out = capsys.readouterr().out
    assert "flash" in out and "of 65536 B budget" in out and "worst-case stack" in out


def test_flash_without_any_tool_is_one_clear_line(monkeypatch, tmp_path, capsys):
    real_which = shutil.which
    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: None if name in ("st-flash", "openocd", "pio") else real_which(name, *a, **k))
    monkeypatch.setenv("HOME", str(tmp_path))
    assert main(["firmware", "flash"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rfv firmware: no flashing tool found")


def test_size_of_missing_file_is_one_line(capsys, tmp_path):
    assert main(["firmware", "size", "--elf", str(tmp_path / "nope.elf")]) == 2
    assert capsys.readouterr().err.strip() == f"rfv firmware: no such ELF file: {tmp_path / 'nope.elf'}"


def test_missing_tool_names_its_debian_package_and_the_drive_fallback(monkeypatch, tmp_path, capsys):
    """A missing flashing tool is named with the Debian package that provides it, and the
    NUCLEO's USB drive as the fallback."""
    real_which = shutil.which
    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: None if name in ("st-flash", "openocd", "pio") else real_which(name, *a, **k))
    monkeypatch.setenv("HOME", str(tmp_path))
    assert main(["firmware", "flash", "--tool", "st-flash"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "st-flash is not installed (Debian package stlink-tools)" in err
    assert "sudo apt install openocd" in err and "NODE_F767ZI" in err


def _fake_st_flash(tmp_path, monkeypatch, flip: bool):
    """An st-flash on PATH that 'writes' to a file and reads it back (one bit flipped if asked)."""
    chip = tmp_path / "chip.bin"
    script = tmp_path / "bin" / "st-flash"
    script.parent.mkdir()
    script.write_text(f"""#!/bin/sh
if [ "$1" = "--reset" ]; then cp "$3" {chip}; exit 0; fi
if [ "$1" = "read" ]; then
  python3 -c "import sys; d = bytearray(open('{chip}', 'rb').read()); d[100] ^= {1 if flip else 0}; open(sys.argv[1], 'wb').write(d)" "$2"
  exit 0
fi
exit 1
""")
    script.chmod(0o755)
    monkeypatch.setenv("PATH", f"{script.parent}:/usr/bin:/bin")
    monkeypatch.setenv("HOME", str(tmp_path))


def test_flash_verifies_by_reading_back(monkeypatch, tmp_path, capsys):
    _fake_st_flash(tmp_path, monkeypatch, flip=False)
    assert main(["firmware", "flash", "--tool", "st-flash"]) == 0
    assert "verified:" in capsys.readouterr().out


def test_flash_that_does_not_read_back_the_same_fails(monkeypatch, tmp_path, capsys):
    _fake_st_flash(tmp_path, monkeypatch, flip=True)
    assert main(["firmware", "flash", "--tool", "st-flash"]) == 2
    err = capsys.readouterr().err
    assert "verify failed: flash differs" in err and "0x08000064" in err
