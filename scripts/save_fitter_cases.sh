#!/usr/bin/env bash
# Saves the bundled layout model's own outputs on the labelled real panoramas of ../shared/data/layout as the
# fitter's regression cases (tests/data/layout_network_outputs/<stem>/{boundary,corner}.npy). The panoramas and
# labels stay in ../shared (research licences); only the model's outputs are committed. Run it again after the
# bundled model changes:
#
#   scripts/save_fitter_cases.sh [MODEL.onnx]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
MODEL="${1:-$ROOT/assets/models/layout-1d.onnx}"
DATA="$ROOT/../shared/data/layout"
OUT="$ROOT/tests/data/layout_network_outputs"
cd "$ROOT"
cargo build --release -q -p parse3d-cli
ORT_DYLIB_PATH="${ORT_DYLIB_PATH:-$("$ROOT/.venv/bin/python" "$ROOT/scripts/ort_lib.py")}"
export ORT_DYLIB_PATH
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
# The sets of tests/layout_fit_network.rs: images beside label_cor files of the same stem.
for pair in panocontext/img:panocontext/label_cor matterportlayout/img:matterportlayout/label_cor \
  zind/sample_tour_000/img:zind/sample_tour_000/label_cor_layout_visible; do
  for img in "$DATA/${pair%%:*}"/*; do
    stem="$(basename "${img%.*}")"
    [ -f "$DATA/${pair##*:}/$stem.txt" ] && ln -s "$img" "$TMP/$(basename "$img")"
  done
done
# The datasets ship aligned panoramas, so the network sees them as they are.
target/release/parse3d layout "$TMP"/* --model "$MODEL" --no-align --save-raw -o "$TMP/out" >/dev/null
rm -rf "$OUT"
mkdir -p "$OUT"
for dir in "$TMP"/out/*/; do
  stem="$(basename "$dir")"
  mkdir -p "$OUT/$stem"
  cp "$dir/boundary.npy" "$dir/corner.npy" "$OUT/$stem/"
done
echo "saved $(ls "$OUT" | wc -l) cases into $OUT"
