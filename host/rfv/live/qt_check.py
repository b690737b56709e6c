"""Can Qt open a window here? Checked before `rfv live`, `rfv replay` or `rfv demo` start
anything, so a missing library is one line naming it and the fix, not Qt's abort text.

Three checks, cheapest first:
1. the [live] packages (PySide6, pyqtgraph) are installed;
2. the platform plugin Qt will load (QT_QPA_PLATFORM, else xcb with DISPLAY, wayland with
   WAYLAND_DISPLAY) finds every shared library it links (``ldd`` on the plugin file, in
   this process's environment); a missing one is named with its Debian package;
3. for a display platform (xcb, wayland), a child process creates a QGuiApplication: it
   fails, without taking this process down, if the display cannot be reached.

This module imports no Qt itself. `python3 -m rfv.live.qt_check --missing-packages` prints the
Debian packages of the libraries the plugins lack (scripts/setup.sh installs them).
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from rfv.errors import RfvError

#: How to install the window's Python packages.
LIVE_EXTRA = "pip install 'rfv[live]' (or bash scripts/setup.sh)"

#: Shared libraries of Qt's platform plugins (libqxcb.so, libqoffscreen.so) -> the Debian 12
#: package that ships them. The xcb ones are what Qt 6.5+ needs for a window on X11.
DEBIAN_PACKAGES = {
    "libxcb-cursor.so.0": "libxcb-cursor0",
    "libxcb-icccm.so.4": "libxcb-icccm4",
    "libxcb-keysyms.so.1": "libxcb-keysyms1",
    "libxcb-shape.so.0": "libxcb-shape0",
    "libxcb-xkb.so.1": "libxcb-xkb1",
    "libxkbcommon-x11.so.0": "libxkbcommon-x11-0",
    "libxkbcommon.so.0": "libxkbcommon0",
    "libxcb-render-util.so.0": "libxcb-render-util0",
    "libxcb-image.so.0": "libxcb-image0",
    "libxcb-randr.so.0": "libxcb-randr0",
    "libxcb-util.so.1": "libxcb-util1",
    "libxcb-shm.so.0": "libxcb-shm0",
    "libxcb-sync.so.1": "libxcb-sync1",
    "libxcb-xfixes.so.0": "libxcb-xfixes0",
    "libxcb-render.so.0": "libxcb-render0",
    "libxcb.so.1": "libxcb1",
    "libX11-xcb.so.1": "libx11-xcb1",
    "libX11.so.6": "libx11-6",
    "libGL.so.1": "libgl1",
    "libEGL.so.1": "libegl1",
    "libfontconfig.so.1": "libfontconfig1",
    "libfreetype.so.6": "libfreetype6",
    "libdbus-1.so.3": "libdbus-1-3",
    "libglib-2.0.so.0": "libglib2.0-0",
    "libgthread-2.0.so.0": "libglib2.0-0",
    "libwayland-client.so.0": "libwayland-client0",
    "libwayland-cursor.so.0": "libwayland-cursor0",
}

#: Seconds the child process may take to start Qt (a loaded 2-core machine: generous).
PROBE_TIMEOUT_S = 60.0

_PROBE = ("import sys\n"
          "from PySide6.QtGui import QGuiApplication\n"
          "app = QGuiApplication(sys.argv[:1])\n"
          "print('platform', app.platformName(), flush=True)\n")


def _installed(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def require_live_packages(command: str) -> None:
    """RfvError unless PySide6 and pyqtgraph (the [live] extra) can be imported."""
    missing = [n for n in ("PySide6", "pyqtgraph") if not _installed(n)]
    if missing:
        raise RfvError(f"{command} needs {' and '.join(missing)} (the [live] extra): {LIVE_EXTRA}")


def platform_name(env: dict | None = None) -> str | None:
    """The Qt platform plugin a QGuiApplication would load (None: no display at all)."""
    env = os.environ if env is None else env
    requested = env.get("QT_QPA_PLATFORM", "").strip()
    if requested:
        return requested.split(";")[0].split(":")[0]
    if sys.platform == "darwin":
        return "cocoa"
    if sys.platform == "win32":
        return "windows"
    if env.get("DISPLAY"):
        return "xcb"
    if env.get("WAYLAND_DISPLAY"):
        return "wayland"
    return None


def plugin_dirs(env: dict | None = None) -> list[Path]:
    """Where Qt looks for platform plugins: QT_QPA_PLATFORM_PLUGIN_PATH, then PySide6's own."""
    env = os.environ if env is None else env
    dirs = [Path(p) for p in env.get("QT_QPA_PLATFORM_PLUGIN_PATH", "").split(os.pathsep) if p]
    spec = importlib.util.find_spec("PySide6")
    if spec is not None and spec.origin:
        dirs.append(Path(spec.origin).parent / "Qt" / "plugins" / "platforms")
    return dirs


def plugin_file(name: str, env: dict | None = None) -> Path | None:
    for d in plugin_dirs(env):
        f = d / f"libq{name}.so"
        if f.is_file():
            return f
    return None


def missing_libraries(plugin: Path, env: dict | None = None) -> list[str]:
    """Shared libraries `plugin` links that the dynamic loader cannot find (``ldd``; empty
    when ldd is not there: the child-process check still runs)."""
    ldd = shutil.which("ldd")
    if ldd is None:
        return []
    r = subprocess.run([ldd, str(plugin)], capture_output=True, text=True, timeout=30,
                       env=dict(os.environ if env is None else env))
    found = re.findall(r"^\s*(\S+)\s+=>\s+not found", r.stdout, flags=re.M)
    return list(dict.fromkeys(found))  # once each, in ldd's order


def missing_message(libs: list[str], platform: str) -> str:
    """One line: which libraries are missing, their Debian packages, the command that fixes it."""
    pkgs = list(dict.fromkeys(DEBIAN_PACKAGES.get(lib, "") for lib in libs))
    known = [p for p in pkgs if p]
    names = ", ".join(libs)
    where = f"Qt's {platform} platform plugin"
    if known and len(known) == len(pkgs):
        return (f"cannot open a window: {where} needs {names}, which is missing (Debian package"
                f"{'s' if len(known) > 1 else ''} {' '.join(known)}): run `apt-get install "
                f"{' '.join(known)}` as root, or bash scripts/setup.sh")
    return (f"cannot open a window: {where} needs {names}, which is missing: install the package "
            "that provides it (apt-file search NAME), or bash scripts/setup.sh")


def _probe_error(stderr: str, returncode: int, platform: str) -> str:
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    useful = [ln for ln in lines if "could not connect to display" in ln
              or "Could not load the Qt platform plugin" in ln or "cannot open" in ln.lower()]
    reason = (useful or lines or [f"exit status {returncode}"])[0]
    if "could not connect to display" in reason:
        return (f"cannot open a window: {reason} (is the X server running, and DISPLAY="
                f"{os.environ.get('DISPLAY', '')} right? `rfv record` needs no display)")
    return f"cannot open a window: Qt's {platform} platform failed to start: {reason}"


def check_qt(command: str, env: dict | None = None, probe: bool = True) -> str:
    """RfvError (one line) unless Qt can open a window here; returns the platform name."""
    require_live_packages(command)
    env = dict(os.environ if env is None else env)
    platform = platform_name(env)
    if platform is None:
        raise RfvError("no display to open a window on (set DISPLAY, or QT_QPA_PLATFORM="
                       "offscreen with --duration/--screenshot; `rfv record` needs no display)")
    if not sys.platform.startswith("linux"):
        return platform
    plugin = plugin_file(platform, env)
    if plugin is None:
        raise RfvError(f"cannot open a window: Qt has no platform plugin {platform!r} "
                       f"(QT_QPA_PLATFORM={env.get('QT_QPA_PLATFORM', '')!r}; try xcb or offscreen)")
    libs = missing_libraries(plugin, env)
    if libs:
        raise RfvError(missing_message(libs, platform))
    if probe and platform in ("xcb", "wayland"):
        try:
            r = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                               timeout=PROBE_TIMEOUT_S, env=env)
        except subprocess.TimeoutExpired:
            raise RfvError(f"cannot open a window: Qt's {platform} platform did not start within "
                           f"{PROBE_TIMEOUT_S:g} s (is the display responding?)") from None
        if r.returncode != 0:
            raise RfvError(_probe_error(r.stderr, r.returncode, platform))
    return platform


def missing_packages() -> list[str]:
    """Debian packages of the libraries that the xcb and offscreen plugins lack here."""
    out: list[str] = []
    for name in ("xcb", "offscreen"):
        plugin = plugin_file(name)
        if plugin is None:
            continue
        for lib in missing_libraries(plugin):
            pkg = DEBIAN_PACKAGES.get(lib)
            if pkg and pkg not in out:
                out.append(pkg)
    return out


if __name__ == "__main__":
    if sys.argv[1:] == ["--missing-packages"]:
        print(" ".join(missing_packages()))
    else:
        print("usage: python3 -m rfv.live.qt_check --missing-packages", file=sys.stderr)
        sys.exit(2)
