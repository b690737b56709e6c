#!/usr/bin/env bash
# Installs what is missing on a Debian 12 machine with Python 3.11, as root. Idempotent:
# a second run with nothing missing takes a few seconds.
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian packages: the C++ toolchains, the Cortex-M toolchain and newlib, Catch2 for the
# core's unit tests, QEMU for the emulated Cortex-M7, Xvfb for a live window without a screen,
# clang-format for the C++ style (.clang-format).
need=()
command -v g++ >/dev/null || need+=(g++)
command -v cmake >/dev/null || need+=(cmake)
command -v arm-none-eabi-gcc >/dev/null || need+=(gcc-arm-none-eabi binutils-arm-none-eabi)
[ -d /usr/lib/arm-none-eabi/newlib ] || [ -d /usr/lib/arm-none-eabi/lib ] || need+=(libnewlib-arm-none-eabi)
[ -e /usr/include/newlib/c++ ] || need+=(libstdc++-arm-none-eabi-newlib libnewlib-arm-none-eabi)
[ -e /usr/include/catch2/catch.hpp ] || need+=(catch2)
command -v qemu-system-arm >/dev/null || need+=(qemu-system-arm)
command -v Xvfb >/dev/null || need+=(xvfb)
command -v clang-format >/dev/null || need+=(clang-format)
command -v xwd >/dev/null || need+=(x11-apps)  # xwd: screenshots from the X server (window tests)
# Shared libraries Qt (PySide6 from PyPI) loads for the offscreen and X11 (xcb) platforms; the
# xcb plugin's list is `ldd PySide6/Qt/plugins/platforms/libqxcb.so`, and after the Python
# packages are installed rfv.live.qt_check names any library it still lacks (below).
for pkg in libegl1 libgl1 libxkbcommon0 libfontconfig1 libdbus-1-3 libglib2.0-0 \
           libxcb-cursor0 libxcb-icccm4 libxcb-keysyms1 libxcb-shape0 libxcb-xkb1 libxkbcommon-x11-0 \
           libxcb-render-util0 libxcb-image0 libxcb-randr0 libxcb-util1 libxcb-shm0 libxcb-sync1 \
           libxcb-xfixes0 libxcb-render0 libx11-xcb1 libxcb1 libx11-6 libfreetype6; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

# Python packages, from pyproject.toml; skipped when pyproject.toml has not changed since.
stamp=.setup-stamp
sum=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$sum" ] || ! python3 -c "import rfv" 2>/dev/null; then
  echo "setup: installing Python packages"
  python3 -m pip install -q --disable-pip-version-check -e ".[all,dev]"
  echo "$sum" > "$stamp"
fi

# Qt's platform plugins as installed: any library they link that is still missing, by its
# Debian package (a newer PySide6 can need one more than the list above).
qt_missing=$(python3 -m rfv.live.qt_check --missing-packages 2>/dev/null || true)
if [ -n "$qt_missing" ]; then
  echo "setup: installing the libraries Qt's platform plugins need: $qt_missing"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -qq --no-install-recommends $qt_missing >/dev/null
fi
