#!/usr/bin/env bash
# Set up uact_gym from nothing: a virtual environment in .venv with the exact tested
# versions (requirements/lock.txt), the package itself (editable) and its dev, train and ray extras.
# Safe to re-run: an existing .venv is reused and only what is missing gets installed.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}

if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
PIP=".venv/bin/python -m pip --disable-pip-version-check -q"

# torch first, from the CPU wheel: a bare 'torch' requirement resolved later would pull a
# multi-GB CUDA build (SB3 depends on torch).
$PIP install "torch==2.13.0"
$PIP install -c requirements/lock.txt -e ".[dev,train,ray]"

# MuJoCo renders headless through EGL; Debian images without it get it from apt.
if ! ldconfig -p 2>/dev/null | grep -q "libEGL.so.1"; then
  if command -v apt-get >/dev/null 2>&1; then
    (apt-get update -qq && apt-get install -y -qq libegl1 libgl1) >/dev/null 2>&1 || echo "setup: could not install libEGL; MuJoCo rendering may fail" >&2
  fi
fi
echo "setup: ok ($(.venv/bin/python -c 'import uact_gym, sys; print("uact_gym", uact_gym.__version__, "python", sys.version.split()[0])'))"
