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
# Shared libraries Qt (PySide6 from PyPI) loads for the offscreen and X11 platforms.
for pkg in libegl1 libgl1 libxkbcommon0 libfontconfig1 libdbus-1-3 libglib2.0-0; do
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
  python3 -m pip install -q --disable-pip-version-check -e ".[dev]"
  echo "$sum" > "$stamp"
fi
