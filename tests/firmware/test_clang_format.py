"""C++ sources kept in the repository's style (.clang-format at the top; scripts/setup.sh installs
clang-format). Folders are listed here once they have been formatted; the rest of firmware/ is
close to the style and is formatted file by file as it is edited."""

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FORMATTED = ["firmware/boards/mps2_an500"]


def test_formatted_folders_match_the_style():
    exe = shutil.which("clang-format")
    if exe is None:
        pytest.skip("clang-format is not installed (bash scripts/setup.sh installs it)")
    files = sorted(p for d in FORMATTED for p in (REPO / d).iterdir() if p.suffix in (".cpp", ".hpp", ".h"))
    assert len(files) >= 8
    r = subprocess.run([exe, "--dry-run", "--Werror", *map(str, files)], capture_output=True, text=True,
                       cwd=REPO)
    assert r.returncode == 0, r.stderr[-3000:]
