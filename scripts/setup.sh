#!/usr/bin/env bash
# Installs what parse3d's tests and Python package need, into ./.venv, from PyPI only:
# numpy, maturin, pytest, pillow (the JPEG augmentation of parse3d_train, tested by pytest), and the onnxruntime
# wheel whose shared library parse3d-infer loads.
# Safe to run again; it only installs what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
if ! .venv/bin/python -c "import numpy, maturin, pytest, onnxruntime, PIL" >/dev/null 2>&1; then
  .venv/bin/python -m pip install -q --disable-pip-version-check "numpy>=1.21" "maturin>=1.9,<2" "pytest>=7" \
    "onnxruntime>=1.31" "pillow>=9"
fi
