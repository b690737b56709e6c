"""rfv.live.qt_check: which plugin Qt loads, the libraries it links, and setup.sh installing them."""

from __future__ import annotations

import re
import subprocess

from hostsupport import REPO
from rfv.live import qt_check

#: Libraries of the plugin that come with the C/C++ runtime (always there) or with PySide6.
RUNTIME = ("libc.so", "libm.so", "libstdc++.so", "libgcc_s.so", "ld-linux", "linux-vdso",
           "libpthread.so", "libdl.so", "librt.so")


def test_platform_name_follows_qt():
    assert qt_check.platform_name({"QT_QPA_PLATFORM": "offscreen"}) == "offscreen"
    assert qt_check.platform_name({"QT_QPA_PLATFORM": "wayland;xcb"}) == "wayland"
    assert qt_check.platform_name({"QT_QPA_PLATFORM": "vnc:size=800x600"}) == "vnc"
    assert qt_check.platform_name({"DISPLAY": ":3"}) == "xcb"
    assert qt_check.platform_name({"WAYLAND_DISPLAY": "wayland-0"}) == "wayland"
    assert qt_check.platform_name({}) is None


def test_every_system_library_of_the_xcb_plugin_has_its_package_in_setup():
    """ldd of libqxcb.so: each library outside PySide6 and the C/C++ runtime has a Debian
    package in qt_check.DEBIAN_PACKAGES, and scripts/setup.sh installs that package."""
    plugin = qt_check.plugin_file("xcb", {})
    out = subprocess.run(["ldd", str(plugin)], capture_output=True, text=True, check=True).stdout
    libs = re.findall(r"^\s*(\S+)\s+=>\s+(\S+)", out, flags=re.M)
    direct = subprocess.run(["readelf", "-d", str(plugin)], capture_output=True, text=True,
                            check=True).stdout if _has("readelf") else out
    needed = re.findall(r"\(NEEDED\)\s+Shared library: \[(\S+)\]", direct) or [n for n, _ in libs]
    setup = set(re.findall(r"[\w.+-]+", (REPO / "scripts" / "setup.sh").read_text()))
    system = [n for n in needed if not n.startswith("libQt6") and not n.startswith(RUNTIME)]
    assert "libxcb-cursor.so.0" in system and len(system) >= 15
    for lib in system:
        pkg = qt_check.DEBIAN_PACKAGES.get(lib)
        assert pkg is not None, f"{lib}: no Debian package in rfv.live.qt_check.DEBIAN_PACKAGES"
        assert pkg in setup, f"{pkg} not in setup.sh"


def test_missing_message_names_library_package_and_fix():
    msg = qt_check.missing_message(["libxcb-cursor.so.0", "libxcb-icccm.so.4"], "xcb")
    assert "\n" not in msg
    assert "libxcb-cursor.so.0, libxcb-icccm.so.4" in msg
    assert "apt-get install libxcb-cursor0 libxcb-icccm4" in msg
    unknown = qt_check.missing_message(["libnotinthetable.so.3"], "xcb")
    assert "libnotinthetable.so.3" in unknown and "apt-file search" in unknown


def _has(tool: str) -> bool:
    import shutil
    return shutil.which(tool) is not None
