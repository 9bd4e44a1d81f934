#!/usr/bin/env bash
# Trains parse3d's bundled layout-1d network end to end from a clean checkout, then evaluates it.
#
#   scripts/train_model.sh [OUT_DIR] [extra arguments of python -m parse3d_train.train]
#
# Everything comes from PyPI: a separate ./.venv-train gets torch, onnx, pillow, numpy and maturin (torch's Linux
# wheel on PyPI pulls its CUDA libraries, several GB; training runs on the CPU). It builds parse3d's release wheel
# (the synthetic rooms and the alignment used for the training data are parse3d's own), renders the rooms,
# trains within a fixed wall-clock budget (`--minutes`, default 90), exports OUT_DIR/layout-1d.onnx with the
# contract metadata and measures it with `parse3d eval-layout` (held-out synthetic rooms, and the real panoramas
# of ../shared/data/layout when present) into OUT_DIR/eval/summary.json. Copy the ONNX file to
# assets/models/layout-1d.onnx to ship it.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="$(realpath -m "${1:-$ROOT/runs/layout1d}")"
shift || true
cd "$ROOT"
scripts/setup.sh
VENV="$ROOT/.venv-train"
if [ ! -x "$VENV/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --disable-pip-version-check torch onnx pillow "numpy>=1.21" "maturin>=1.9,<2"
cargo build --release -p parse3d-cli
(cd python && "$VENV/bin/maturin" build --release -q -o "$ROOT/target/wheels-train")
"$VENV/bin/python" -m pip install -q --force-reinstall --no-deps "$(ls -t "$ROOT"/target/wheels-train/parse3d-*.whl | head -1)"
ORT_DYLIB_PATH="$("$ROOT/.venv/bin/python" "$ROOT/scripts/ort_lib.py")"
export ORT_DYLIB_PATH
mkdir -p "$OUT"
# Run outside python/ so that the installed wheel (with its native module), not the source tree, is imported.
cd "$OUT"
REAL=()
if [ -d "$ROOT/../shared/data/layout" ]; then
  # The curve on real panoramas, every epoch, for the model card (never used to choose the checkpoint).
  REAL=(--real "$ROOT/../shared/data/layout" --parse3d "$ROOT/target/release/parse3d")
fi
"$VENV/bin/python" -m parse3d_train.train "$OUT" "${REAL[@]}" "$@"
"$VENV/bin/python" -m parse3d_train.evaluate --model "$OUT/layout-1d.onnx" --parse3d "$ROOT/target/release/parse3d" \
  --real "$ROOT/../shared/data/layout" --out "$OUT/eval"
