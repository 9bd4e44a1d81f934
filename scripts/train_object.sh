#!/usr/bin/env bash
# Trains parse3d's bundled object networks (contracts `silhouette-completion` and `point-cloud`, MODELS.md) from a
# clean checkout, on the CPU:
#
#   scripts/train_object.sh [OUT_DIR] [MINUTES] [VARIANT_MINUTES] [CLOUD_MINUTES] [MASK_MINUTES] [COMPLETION_MINUTES]
#
# 1. data: `cargo run -p parse3d-object --example synth_objects` cuts the training samples out of parse3d-scene's
#    synthetic scenes, seeds 0-799 (OUT_DIR/data/train-*), and the held-out samples, seeds 900000-900079
#    (OUT_DIR/heldout): about 2,100 and 200 samples, 5 minutes on one core;
# 2. the two 4-channel models, in parallel, one thread each, MINUTES (default 40) of training each, exported after
#    10 minutes and at the end (OUT_DIR/completion/model.onnx, OUT_DIR/cloud/model.onnx);
# 3. the mask-only completion and the RGB-only point-cloud variants, in parallel, VARIANT_MINUTES (default 30);
# 4. the 4-channel point-cloud model resumed until CLOUD_MINUTES (default 145) of training in all, the learning
#    rate's cosine restarted over the new budget (the shipped model: 40 minutes, then resumed to 145, 6,400 steps),
#    and beside it the 4-channel completion resumed likewise to COMPLETION_MINUTES (default 80; the shipped
#    silhouette-completion.onnx: 40 minutes, then resumed to 80);
# 5. then, on the second core, the mask-only completion resumed likewise, to 140 minutes and then to MASK_MINUTES
#    (default 265) in all (the shipped silhouette-completion-mask.onnx: 30 minutes, 140 (6,875 steps), then 265
#    (12,509 steps)).
# A rerun with the same OUT_DIR resumes each stopped training from its checkpoint. Copy OUT_DIR/completion,
# completion-mask and cloud's model.onnx to assets/models/silhouette-completion.onnx,
# silhouette-completion-mask.onnx and point-cloud.onnx to ship them; the figures are
# `python -m parse3d_train.object.evaluate` (BENCHMARKS.md, "Objects beyond occlusion").
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="$(realpath -m "${1:-$ROOT/runs/objects}")"
MIN="${2:-40}"
VMIN="${3:-30}"
CMIN="${4:-145}"
MMIN="${5:-265}"
COMIN="${6:-80}"
cd "$ROOT"
VENV="${VENV:-$ROOT/.venv-train}"
"$VENV/bin/python" -c "import torch, onnx, numpy" 2>/dev/null ||
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check torch onnx "numpy>=1.21"
cargo build -j 1 -p parse3d-object --example synth_objects
GEN="${CARGO_TARGET_DIR:-$ROOT/target}/debug/examples/synth_objects"
for c in 0 1 2 3; do
  a=$((c * 200))
  [ -f "$OUT/data/train-$c/samples.json" ] || nice -n 10 "$GEN" --seeds "$a..$((a + 200))" -o "$OUT/data/train-$c"
done
[ -f "$OUT/heldout/samples.json" ] || nice -n 10 "$GEN" --seeds 900000..900080 -o "$OUT/heldout"
train() {
  PYTHONPATH="$ROOT/python" nice -n 10 "$VENV/bin/python" -m parse3d_train.object.train "$@"
}
train completion "$OUT/data" "$OUT/completion" --minutes "$MIN" > "$OUT/completion.log" 2>&1 &
train cloud "$OUT/data" "$OUT/cloud" --minutes "$MIN" > "$OUT/cloud.log" 2>&1 &
wait
train completion "$OUT/data" "$OUT/completion-mask" --channels 1 --minutes "$VMIN" > "$OUT/completion-mask.log" 2>&1 &
train cloud "$OUT/data" "$OUT/cloud-rgb" --channels 3 --minutes "$VMIN" > "$OUT/cloud-rgb.log" 2>&1 &
wait
train cloud "$OUT/data" "$OUT/cloud" --minutes "$CMIN" >> "$OUT/cloud.log" 2>&1 &
# On the other core: the 4-channel completion's resume, then the shipped mask-only model's two resumes, to 140
# minutes and then on (each resume restarts the cosine schedule).
(train completion "$OUT/data" "$OUT/completion" --minutes "$COMIN" >> "$OUT/completion.log" 2>&1 &&
  train completion "$OUT/data" "$OUT/completion-mask" --channels 1 --minutes "$((MMIN < 140 ? MMIN : 140))" &&
  train completion "$OUT/data" "$OUT/completion-mask" --channels 1 --minutes "$MMIN") >> "$OUT/completion-mask.log" 2>&1 &
wait
