#!/usr/bin/env bash
# The scene figures of issue 12 on held-out synthetic scenes: GT regions, a library holding each
# scene's true models among 5 others per class (metric), then `parse3d eval-scene` with the bbox
# baseline, and the alignment accuracy (centre within 10 cm, yaw within 15 degrees).
#
#   benches/scene_eval.sh [FIRST_SEED] [COUNT] [WORK_DIR]     (defaults: 9700 50 /tmp/parse3d-scene-eval)
#
# PARSE3D names the binary (default: target/release/parse3d, built if missing); REGIONS=auto uses the automatic
# region proposals instead of the GT instance masks; MODEL=CLASSIFIER.onnx passes `--model` (Eq. 4.4 with a region
# classifier, e.g. assets/models/region-class.onnx).
set -euo pipefail
cd "$(dirname "$0")/.."
first=${1:-9700}
count=${2:-50}
work=${3:-/tmp/parse3d-scene-eval}
bin=${PARSE3D:-target/release/parse3d}
[ -x "$bin" ] || cargo build --release -p parse3d-cli
rm -rf "$work" && mkdir -p "$work/libs" "$work/pred"
"$bin" synth-scene --seed "$first" --count "$count" -o "$work/gt" > /dev/null
"$bin" synth-library --per-class 5 --seed 4242 -o "$work/lib5" > /dev/null
start=$(date +%s.%N)
for dir in "$work"/gt/*/; do
  name=$(basename "$dir")
  lib="$work/libs/$name"
  cp -r "$work/lib5" "$lib"
  # The scene's own models, renamed so that they do not replace a procedural one of the same name.
  for f in "$dir"library/*/*.obj; do
    class=$(basename "$(dirname "$f")")
    mkdir -p "$lib/$class"
    cp "$f" "$lib/$class/$(basename "$f" .obj)_true.obj"
  done
  regions=(--regions instances)
  [ "${REGIONS:-gt}" = auto ] && regions=()
  model=()
  [ -n "${MODEL:-}" ] && model=(--model "$MODEL")
  "$bin" scene "$dir" "${regions[@]}" "${model[@]}" --library "$lib" --library-units m -o "$work/pred" \
    | tee -a "$work/scene.log"
done
end=$(date +%s.%N)
echo "scene: $(echo "($end - $start) / $count" | bc -l | cut -c1-5) s per scene (wall, incl. process start and library reads)"
"$bin" eval-scene "$work/pred" "$work/gt" --baseline bbox --json > "$work/eval.json"
"$bin" eval-scene "$work/pred" "$work/gt" --baseline bbox | tail -30
python3 - "$work" <<'PY'
import json, math, sys, pathlib
work = pathlib.Path(sys.argv[1])

def verts(path):
    return [list(map(float, l.split()[1:4])) for l in open(path) if l.startswith("v ")]

def placed_centre_and_yaw(obj_path, rows):
    v = verts(obj_path)
    lo = [min(p[k] for p in v) for k in range(3)]
    hi = [max(p[k] for p in v) for k in range(3)]
    c = [(lo[k] + hi[k]) / 2 for k in range(3)]
    w = [sum(rows[i][j] * c[j] for j in range(3)) + rows[i][3] for i in range(3)]
    return w, math.atan2(rows[1][0], rows[0][0])

def cam_from_world(cam):
    m = cam["world_from_camera"]
    r = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [m[i][3] for i in range(3)]
    return r, [-sum(r[i][j] * t[j] for j in range(3)) for i in range(3)]

ok = ok180 = total = 0
for gt_dir in sorted((work / "gt").iterdir()):
    gt = json.load(open(gt_dir / "scene.json"))
    pred_path = work / "pred" / gt_dir.name / "scene.json"
    if not pred_path.exists():
        continue
    pred = json.load(open(pred_path))
    by_region = {o["region"]: o for o in pred["objects"]}
    for o in gt["objects"]:
        if o["visible_pixels"] < 300:
            continue
        total += 1
        p = by_region.get(o["id"])
        if p is None:
            continue
        gc, gy = placed_centre_and_yaw(gt_dir / o["model"], o["world_from_model"])
        pc, py = placed_centre_and_yaw(pred_path.parent / p["model"], p["world_from_model"])
        d = math.dist(gc, pc)
        e = abs((py - gy + math.pi) % (2 * math.pi) - math.pi)
        e180 = min(e, math.pi - e)
        ok += d <= 0.10 and e <= math.radians(15)
        ok180 += d <= 0.10 and e180 <= math.radians(15)
print(f"alignment: {ok}/{total} = {ok / max(total, 1):.3f} of GT objects (>= 300 visible px) within 10 cm and 15 deg; "
      f"{ok180 / max(total, 1):.3f} with yaw modulo 180 deg")
PY
