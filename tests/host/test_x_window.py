"""`rfv live` and `rfv demo` in a real X window (Xvfb, Qt's xcb platform, not offscreen),
checked by screenshots taken from the X server; and the one-line error when a library of Qt's
xcb plugin is missing."""

from __future__ import annotations

import gc
import os
import re
import shutil
import subprocess
import sys
import threading
import time

import pytest

import xserver
from hostframes import stream_bytes
from hostsupport import OUTPUT, REPO, RFV_MAIN, Pty, rfv_env, send_paced

pytestmark = pytest.mark.skipif(xserver.available() is not None, reason=str(xserver.available()))

#: Colours of curves that only their own plot uses (rfv.live.window.PLOTS): theta1, theta2, yF_dot.
CURVE_COLOURS = {"theta1": "#ffb74d", "theta2": "#ba68c8", "yF_dot": "#f06292"}
BACKGROUND = "#161a1f"  # the plots' background (pyqtgraph background of the window)

#: A drawn curve crosses its plot (about 400 px wide in a 1280 px window): at least one pixel
#: per column; a title key or a blank plot is far less.
MIN_CURVE_PIXELS = 300


def curve_pixels(rgb) -> dict[str, int]:
    return {name: xserver.colour_pixels(rgb, colour) for name, colour in CURVE_COLOURS.items()}


def drawn(rgb) -> bool:
    return all(n >= MIN_CURVE_PIXELS for n in curve_pixels(rgb).values())


def save_png(rgb, name: str) -> None:
    """Keep the screenshot for a person to look at (test-output/host/)."""
    import matplotlib.image
    OUTPUT.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(OUTPUT / name, rgb)


def shoot_until(x, proc, condition, timeout=90.0):
    """Screenshots every 0.5 s until `condition(rgb)` or the process ends; the last one."""
    end = time.monotonic() + timeout
    rgb = x.screenshot()
    while not condition(rgb) and proc.poll() is None and time.monotonic() < end:
        time.sleep(0.5)
        rgb = x.screenshot()
    return rgb


def test_live_draws_curves_in_an_x_window(tmp_path):
    with xserver.Xvfb() as x:
        pty = Pty()
        env = x.env(rfv_env())
        proc = subprocess.Popen([sys.executable, "-c", RFV_MAIN, "live", "--port", pty.name,
                                 "--duration", "60", "--window", "4"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO)
        stop = threading.Event()

        def feed():
            k = 0
            while not stop.is_set():  # 500 frames/s until the test has its screenshot
                send_paced(pty.master, stream_bytes(250, start=k), interval=0.02)
                k += 250
        # Collect garbage here, on the main thread: Qt objects left by earlier tests in this
        # process must not be destroyed by a collection that runs on the sender thread
        # (PySide6 deadlocks destroying widgets off the main thread).
        gc.collect()
        sender = threading.Thread(target=feed, daemon=True)
        try:
            pty.release_slave()
            sender.start()
            rgb = shoot_until(x, proc, drawn, timeout=180)
            counts = curve_pixels(rgb)
            background = xserver.colour_pixels(rgb, BACKGROUND, tol=3)
            save_png(rgb, "x_window_live.png")
        finally:
            proc.terminate()
            out, err = proc.communicate(timeout=30)
            stop.set()
            sender.join(timeout=10)
            pty.close()
    assert all(n >= MIN_CURVE_PIXELS for n in counts.values()), (counts, out, err)
    # the nine plots fill most of the 1280 x 800 window with their background
    assert background > 0.4 * 1280 * 800, background
    assert "Traceback" not in err


def test_demo_in_an_x_window(tmp_path):
    """`rfv demo` runs until its window is closed; SIGTERM closes it once the screenshot shows
    the curves (the command then ends with 143, the capture closed, the board stopped)."""
    with xserver.Xvfb() as x:
        env = x.env(rfv_env())
        proc = subprocess.Popen([sys.executable, "-c", RFV_MAIN, "demo"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                                cwd=tmp_path)
        try:
            rgb = shoot_until(x, proc, drawn, timeout=180)
            counts = curve_pixels(rgb)
            save_png(rgb, "x_window_demo.png")
            proc.terminate()
            out, err = proc.communicate(timeout=180)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
    assert proc.returncode == 143, (out, err)
    assert all(n >= MIN_CURVE_PIXELS for n in counts.values()), (counts, out, err)
    assert "Traceback" not in err
    run_dir = next(p for p in tmp_path.iterdir() if p.name.startswith("rfv-demo-"))
    from rfv.capture import read_capture
    cap = read_capture(run_dir / "demo.mcap")
    assert cap.state == "complete" and cap.counts["/rfv/telemetry"] >= 500  # >= 1 s shown


# -- a library of the xcb plugin missing ----------------------------------------------------------

def _xcb_cursor_path() -> str:
    from rfv.live.qt_check import plugin_file
    r = subprocess.run(["ldd", str(plugin_file("xcb", {}))], capture_output=True, text=True, check=True)
    m = re.search(r"libxcb-cursor\.so\.0 => (\S+)", r.stdout)
    assert m and m.group(1) != "not", r.stdout
    return os.path.realpath(m.group(1))


HIDE = """set -e
mount --bind "$LIBDIR" "$ORIG"
mount --bind "$VIEW" "$LIBDIR"
exec "$@"
"""


def run_with_xcb_cursor_hidden(tmp_path, env, *args):
    """Run `rfv ARGS` in a private mount namespace where the library directory holding
    libxcb-cursor.so.0 is replaced by symlinks to all of its files but that library."""
    if shutil.which("unshare") is None:
        pytest.skip("unshare (util-linux) not installed")
    lib = _xcb_cursor_path()
    libdir = os.path.dirname(lib)
    orig, view = tmp_path / "orig", tmp_path / "view"
    orig.mkdir()
    view.mkdir()
    for name in os.listdir(libdir):
        if not name.startswith("libxcb-cursor.so"):
            os.symlink(orig / name, view / name)
    env = dict(env, LIBDIR=libdir, ORIG=str(orig), VIEW=str(view))
    r = subprocess.run(["unshare", "-m", "sh", "-c", HIDE, "sh", sys.executable, "-c", RFV_MAIN, *args],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    if "unshare:" in r.stderr and "Operation not permitted" in r.stderr:
        pytest.skip("no permission for a private mount namespace here")
    return r


@pytest.mark.parametrize("command", [["live", "--port", "loop://"], ["demo"]])
def test_missing_xcb_library_is_one_line(tmp_path, command):
    with xserver.Xvfb() as x:
        r = run_with_xcb_cursor_hidden(tmp_path, x.env(rfv_env()), *command)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"rfv {command[0]}: cannot open a window:"), lines[0]
    assert "libxcb-cursor.so.0" in lines[0] and "apt-get install libxcb-cursor0" in lines[0]
    assert "Aborted" not in r.stderr and "xcb-cursor0 or libxcb-cursor0 is needed" not in r.stderr
    assert r.stdout == ""  # demo: the board was never started
    assert not any(p.name.startswith("rfv-demo-") for p in tmp_path.iterdir())


def test_unreachable_display_is_one_line(tmp_path):
    env = rfv_env()
    env.pop("QT_QPA_PLATFORM")
    env["DISPLAY"] = ":4097"  # no X server there
    r = subprocess.run([sys.executable, "-c", RFV_MAIN, "live", "--port", "loop://"], capture_output=True,
                       text=True, env=env, cwd=REPO, timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "could not connect to display" in lines[0], r.stderr
