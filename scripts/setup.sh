#!/usr/bin/env bash
# Creates .venv (if missing) and installs the project with its test extras into it.
set -euo pipefail
cd "$(dirname "$0")/.."
# The native-FMU tests run C hosts: cc, binutils (readelf, nm), valgrind, and cmake for FMPy's
# `compile`; clang checks the C sources in MSVC's dialect; the other platforms' binaries are built with
# mingw-w64 (win64) and aarch64 gcc with its C library (aarch64-linux) and run under wine and qemu-user
# (fmus/platforms.py); the report's test opens it in headless Chromium, and `quadload animate --out
# X.mp4` needs ffmpeg (tested). As root (CI), install whichever is missing from the Debian packages.
if [ "$(id -u)" = 0 ]; then
  missing=""
  for tool in cc:build-essential readelf:binutils valgrind:valgrind cmake:cmake make:make chromium:chromium \
              ffmpeg:ffmpeg clang:clang x86_64-w64-mingw32-gcc:gcc-mingw-w64-x86-64 \
              aarch64-linux-gnu-gcc:gcc-aarch64-linux-gnu qemu-aarch64:qemu-user; do
    command -v "${tool%%:*}" >/dev/null 2>&1 || missing="$missing ${tool#*:}"
  done
  [ -x /usr/lib/wine/wine64 ] || missing="$missing wine64"
  [ -f /usr/aarch64-linux-gnu/lib/libm.so.6 ] || missing="$missing libc6-dev-arm64-cross"
  # tests/fmus/test_native_portable_c.py checks the C in MSVC's dialect with clang against wine's MSVC-style
  # C runtime headers
  [ -f /usr/include/wine/wine/msvcrt/stdio.h ] || missing="$missing libwine-dev"
  if [ -n "$missing" ]; then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $missing
  fi
fi
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e '.[test]'
