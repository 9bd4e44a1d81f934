#!/usr/bin/env bash
# Trains parse3d's 3D-PRNN (prnn-encoder + prnn-step, MODELS.md) on the CPU from procedural furniture, then
# exports both ONNX models and the feature bank into OUT_DIR.
#
#   scripts/train_prnn.sh [OUT_DIR] [extra arguments of python -m parse3d_train.prnn.train]
#
# PARSE3D=path/to/parse3d skips the release build of the CLI. The training library is
# `parse3d synth-library --per-class 60 --seed 1` (480 models, 5 depth views each); the held-out library of the
# figures in BENCHMARKS.md is `--per-class 5 --seed 2`. Training stops at the wall-clock budget (`--minutes`,
# default 40) and resumes from OUT_DIR/checkpoint.pt when run again. Copy OUT_DIR/prnn-*.onnx and
# OUT_DIR/prnn-bank.json to assets/models/ to ship them. The ground-truth sequences are the parser's cuboids of each
# model, the seed's pipeline (`python -m parse3d_train.prnn.parsed`, each cuboid in canonical form; it prints the
# parser's check against the parts): the shipped models, 40 minutes. SEQUENCES=parts trains on the models' exact
# parts instead (the earlier shipped models; BENCHMARKS.md compares the two). The shipped models were trained on the
# parser of commit 6a13e25: to reproduce them, build the CLI there and pass it as PARSE3D (the model card, "Reproducing
# them", gives the figures of today's parser).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="$(realpath -m "${1:-$ROOT/runs/prnn}")"
shift || true
VENV="${VENV:-$ROOT/.venv-train}"
if [ -z "${PARSE3D:-}" ]; then
  (cd "$ROOT" && cargo build --release -p parse3d-cli)
  PARSE3D="$ROOT/target/release/parse3d"
fi
mkdir -p "$OUT"
[ -d "$OUT/library" ] || "$PARSE3D" synth-library --per-class 60 --seed 1 -o "$OUT/library"
[ -d "$OUT/heldout" ] || "$PARSE3D" synth-library --per-class 5 --seed 2 -o "$OUT/heldout"
cd "$ROOT/python"
SEQUENCES="${SEQUENCES:-parser}"
if [ "$SEQUENCES" = parser ] && [ ! -f "$OUT/parsed.json" ]; then
  "$VENV/bin/python" -m parse3d_train.prnn.parsed "$OUT/library" --parse3d "$PARSE3D" > "$OUT/parsed.json.tmp"
  mv "$OUT/parsed.json.tmp" "$OUT/parsed.json"
  cat "$OUT/parsed.json"
fi
"$VENV/bin/python" -m parse3d_train.prnn.train "$OUT/library" "$OUT" --sequences "$SEQUENCES" "$@"
# The held-out depth maps and meshes of the BENCHMARKS.md figures; score the shipped (or these) models with
#   PARSE3D_PRNN_EVAL=$OUT/eval cargo test -p parse3d-infer --test prnn_figures -- --ignored --nocapture
[ -f "$OUT/eval/index.json" ] || "$VENV/bin/python" -m parse3d_train.prnn.heldout "$OUT/heldout" "$OUT/eval"
