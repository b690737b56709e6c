"""A real X server for window tests: Xvfb on a free display, and screenshots taken from the
X server itself (``xwd -root``), not from Qt.

    with Xvfb() as x:
        env = x.env()          # DISPLAY set, QT_QPA_PLATFORM removed
        ...
        rgb = x.screenshot()   # (height, width, 3) uint8
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile

import numpy as np

SCREEN = (1280, 1024)  # width, height [px] of the virtual screen


def available() -> str | None:
    """None if Xvfb and xwd are installed, else what is missing (scripts/setup.sh installs both)."""
    missing = [t for t in ("Xvfb", "xwd") if shutil.which(t) is None]
    return ", ".join(missing) + " not installed (bash scripts/setup.sh)" if missing else None


class Xvfb:
    def __init__(self, size: tuple[int, int] = SCREEN):
        self.size = size
        self.proc: subprocess.Popen | None = None
        self.display = ""

    def __enter__(self) -> "Xvfb":
        r, w = os.pipe()
        # -displayfd: Xvfb picks a free display number and writes it to the pipe when ready
        self.proc = subprocess.Popen(
            ["Xvfb", "-displayfd", str(w), "-screen", "0", f"{self.size[0]}x{self.size[1]}x24",
             "-nolisten", "tcp", "-noreset"], pass_fds=(w,), stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
        os.close(w)
        with os.fdopen(r) as f:
            number = f.readline().strip()
        if not number:
            self.proc.kill()
            self.proc.wait()
            raise RuntimeError("Xvfb did not start")
        self.display = f":{number}"
        return self

    def __exit__(self, *exc) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def env(self, base: dict | None = None) -> dict:
        env = dict(os.environ if base is None else base)
        env["DISPLAY"] = self.display
        env.pop("QT_QPA_PLATFORM", None)
        env.pop("WAYLAND_DISPLAY", None)
        return env

    def screenshot(self) -> np.ndarray:
        """The whole screen as RGB, read from the X server with xwd."""
        with tempfile.NamedTemporaryFile(suffix=".xwd") as f:
            subprocess.run(["xwd", "-root", "-silent", "-display", self.display, "-out", f.name],
                           check=True, timeout=30)
            return read_xwd(open(f.name, "rb").read())


def read_xwd(data: bytes) -> np.ndarray:
    """Decode an XWD file of a 24/32-bit TrueColor screen (what Xvfb -screen WxHx24 gives):
    the big-endian header (XWDFileHeader, 25 CARD32), the window name, the colour map, then
    rows of `bytes_per_line` bytes."""
    hdr = np.frombuffer(data[:100], dtype=">u4")
    header_size, version = int(hdr[0]), int(hdr[1])
    if version != 7:
        raise ValueError(f"not an XWD version 7 file (version {version})")
    width, height = int(hdr[4]), int(hdr[5])
    byte_order, bits_per_pixel, bytes_per_line = int(hdr[7]), int(hdr[11]), int(hdr[12])
    red_mask, green_mask, blue_mask = int(hdr[14]), int(hdr[15]), int(hdr[16])
    ncolors = int(hdr[19])
    if bits_per_pixel not in (24, 32):
        raise ValueError(f"{bits_per_pixel} bits per pixel: only 24 and 32 are read")
    nbytes = bits_per_pixel // 8
    start = header_size + 12 * ncolors
    rows = np.frombuffer(data[start:start + height * bytes_per_line], dtype=np.uint8)
    b = rows.reshape(height, bytes_per_line)[:, :nbytes * width].reshape(height, width, nbytes)
    b = b.astype(np.uint32)
    if byte_order == 0:  # LSBFirst
        b = b[:, :, ::-1]
    px = np.zeros((height, width), dtype=np.uint32)
    for k in range(nbytes):  # most significant byte first
        px = (px << 8) | b[:, :, k]

    def channel(mask: int) -> np.ndarray:
        shift = (mask & -mask).bit_length() - 1
        return ((px & mask) >> shift).astype(np.uint8)

    return np.dstack([channel(red_mask), channel(green_mask), channel(blue_mask)])


def colour_pixels(rgb: np.ndarray, hex_colour: str, tol: int = 12) -> int:
    """How many pixels are within `tol` per channel of `hex_colour` ('#rrggbb')."""
    target = np.array([int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)], dtype=int)
    return int((np.abs(rgb.astype(int) - target).max(axis=2) <= tol).sum())
