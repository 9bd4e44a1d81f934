#!/usr/bin/env bash
# Trains parse3d's bundled region classifier (contract `region-class`, MODELS.md) from a clean checkout.
#
#   scripts/train_region_class.sh [OUT_DIR] [extra arguments of python -m parse3d_train.region_class]
#
# Needs torch, onnx, pillow and numpy in ./.venv-train (scripts/train_model.sh sets it up; this script installs
# them there when missing, from PyPI). Builds the release `parse3d` (its `synth-scene` renders the training
# scenes), then runs python/parse3d_train/region_class.py on the CPU with one thread: 500 training scenes
# (seeds 100000-100499) and 50 held-out ones (300000-300049) cut into crops, a 28-minute training budget, and
# OUT_DIR/region-class.onnx with the contract metadata plus eval.json (held-out accuracy per class). `--resume`
# continues a stopped run. Copy the ONNX file to assets/models/region-class.onnx to ship it.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="$(realpath -m "${1:-$ROOT/runs/region-class}")"
shift || true
cd "$ROOT"
VENV="$ROOT/.venv-train"
if [ ! -x "$VENV/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$VENV"
fi
"$VENV/bin/python" -c "import torch, onnx, PIL, numpy" 2>/dev/null ||
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check torch onnx pillow "numpy>=1.21"
cargo build --release -p parse3d-cli
mkdir -p "$OUT"
PYTHONPATH="$ROOT/python" nice -n 10 "$VENV/bin/python" -m parse3d_train.region_class "$OUT" \
  --parse3d "$ROOT/target/release/parse3d" --minutes 28 "$@"
