#!/usr/bin/env bash
# Fuzzes every parse3d reader with cargo-fuzz (libFuzzer; nightly toolchain): builds all targets of fuzz/, seeds each
# corpus from fuzz/seeds/<target>/ and the matching files of ../shared/data (copied into the gitignored
# fuzz/corpus/<target>/, never committed), runs every target for SECONDS and prints per target the executions, the
# coverage of the last libFuzzer stats line (cov: edges, ft: features) and the crashes. Exits 1 when a target
# crashed (panic, abort, out-of-memory, timeout); the inputs are in fuzz/artifacts/<target>/, the logs in fuzz/logs/.
#
#   scripts/fuzz.sh [SECONDS] [--jobs N] [--targets a,b,...] [--report]
#
# SECONDS: per target (default 600). --jobs N: targets run at once (default 1). --targets: a subset (default all,
# as `cargo fuzz list` gives them). --report: only print the table of the last run's logs. Limits per input:
# -rss_limit_mb=2048 -malloc_limit_mb=1024, -timeout=30 seconds (FUZZ_TIMEOUT). Runs at `nice -n 19` and builds at
# `nice -n 10` (FUZZ_NICE, FUZZ_BUILD_NICE), so a shared machine stays usable; set CARGO_BUILD_JOBS to bound the
# build's parallelism. Seeds above SEED_MAX_BYTES (default 256 KiB) are not copied, and no input grows past it
# (-max_len). FUZZ_LOG_DIR: where the logs go (default fuzz/logs), e.g. for two runs at once.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT="$PWD"
DATA="$ROOT/../shared/data"

SECONDS_PER_TARGET=600
JOBS=1
TARGETS=""
REPORT=0
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) JOBS="$2"; shift 2 ;;
    --jobs=*) JOBS="${1#--jobs=}"; shift ;;
    --targets) TARGETS="$2"; shift 2 ;;
    --targets=*) TARGETS="${1#--targets=}"; shift ;;
    --report) REPORT=1; shift ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *[!0-9]*|"") echo "fuzz.sh: unknown argument '$1' (expected SECONDS, --jobs N or --targets a,b)" >&2; exit 2 ;;
    *) SECONDS_PER_TARGET="$1"; shift ;;
  esac
done
[[ "$JOBS" =~ ^[1-9][0-9]*$ ]] || { echo "fuzz.sh: --jobs needs a positive integer, got '$JOBS'" >&2; exit 2; }
NICE="${FUZZ_NICE:-19}"
BUILD_NICE="${FUZZ_BUILD_NICE:-10}"
SEED_MAX_BYTES="${SEED_MAX_BYTES:-262144}"
TIMEOUT="${FUZZ_TIMEOUT:-30}"
LOGS="${FUZZ_LOG_DIR:-$ROOT/fuzz/logs}"
BIN="$ROOT/fuzz/target/x86_64-unknown-linux-gnu/release"
mkdir -p "$LOGS"

if ! cargo +nightly --version >/dev/null 2>&1; then
  echo "fuzz.sh: needs the nightly toolchain (rustup toolchain install nightly)" >&2
  exit 2
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
  echo "== installing cargo-fuzz (cargo install)"
  nice -n "${FUZZ_BUILD_NICE:-10}" cargo install --locked --quiet cargo-fuzz
fi
[ -n "$TARGETS" ] || TARGETS="$(cargo +nightly fuzz list | paste -sd, -)"
IFS=, read -r -a LIST <<<"$TARGETS"

# Files of ../shared/data that seed each target: `find` arguments below $DATA.
shared_seeds() {
  case "$1" in
    label_cor) find "$DATA/layout" -path '*label_cor*' -name '*.txt' ;;
    horizonnet_json) find "$DATA/layout" -path '*pred*' -name '*.json' ;;
    panoannotator_json) find "$DATA/layout" \( -path '*panoannotator_json*' -o -name '*.panoannotator.json' \) -name '*.json' ;;
    layout_json) find "$DATA/layout" \( -path '*pred*' -o -path '*panoannotator*' \) -name '*.json' ;;
    ply) find "$DATA/meshes" "$DATA/pointclouds" -name '*.ply' ;;
    obj) find "$DATA/meshes" "$DATA/silhouettes" -name '*.obj' ;;
    off) find "$DATA/meshes" -name '*.off' ;;
    gltf) find "$DATA/gltf" \( -name '*.glb' -o -name '*.gltf' \) ;;
    image) find "$DATA/silhouettes" "$DATA/rgbd" \( -name '*.png' -o -name '*.jpg' \) ;;
    camera_json) find "$DATA/rgbd" -name '*.json' ;;
    xyz) find "$DATA/pointclouds" \( -name '*.xyz' -o -name '*.pts' \) ;;
    *) ;;
  esac
}

# The depth target reads its first byte as the encoding (see fuzz/fuzz_targets/depth.rs).
depth_seed() {
  local f="$1" out="$2" pick
  case "$f" in
    */nyu/*.pgm) pick='\000' ;;
    *.pgm) pick='\001' ;;
    *.png) pick='\002' ;;
    *.ppm) pick='\003' ;;
    *) return 0 ;;
  esac
  if [ ! -e "$out/$(basename "$f")" ]; then { printf "$pick"; cat "$f"; } >"$out/$(basename "$f")"; fi
}

# Copies $1 to $2 unless $2 exists or $1 is larger than SEED_MAX_BYTES.
put() {
  if [ -f "$1" ] && [ ! -e "$2" ] && [ "$(stat -c %s "$1")" -le "$SEED_MAX_BYTES" ]; then cp "$1" "$2"; fi
}

seed() {
  local t="$1" out="$ROOT/fuzz/corpus/$1" f
  mkdir -p "$out"
  for f in "$ROOT/fuzz/seeds/$t"/*; do put "$f" "$out/$(basename "$f")"; done
  case "$t" in
    npy) for f in "$ROOT"/tests/data/layout_network_outputs/*/*.npy; do
           put "$f" "$out/$(basename "$(dirname "$f")")_$(basename "$f")"; done ;;
    layout_json) put "$ROOT/assets/samples/room.json" "$out/room.json" ;;
    label_cor) put "$ROOT/assets/samples/room_label_cor.txt" "$out/room_label_cor.txt" ;;
    image) put "$ROOT/assets/samples/room.png" "$out/room.png" ;;
  esac
  if [ ! -d "$DATA" ]; then return 0; fi
  if [ "$t" = depth ]; then
    while IFS= read -r -d '' f; do
      if [ "$(stat -c %s "$f")" -le "$SEED_MAX_BYTES" ]; then depth_seed "$f" "$out"; fi
    done < <(find "$DATA/rgbd" \( -name '*.pgm' -o -name '*.ppm' -o -path '*depth*.png' \) -print0)
    return 0
  fi
  while IFS= read -r f; do
    put "$f" "$out/$(basename "$(dirname "$f")")_$(basename "$f")"
  done < <(shared_seeds "$t")
}

run_one() {
  local t="$1" art="$ROOT/fuzz/artifacts/$1/" rc=0 start
  mkdir -p "$art"
  seed "$t"
  start="$(date +%s)"
  nice -n "$NICE" "$BIN/$t" -max_total_time="$SECONDS_PER_TARGET" -rss_limit_mb=2048 -malloc_limit_mb=1024 \
    -timeout="$TIMEOUT" -max_len="$SEED_MAX_BYTES" -print_final_stats=1 -artifact_prefix="$art" "$ROOT/fuzz/corpus/$t" \
    >"$LOGS/$t.log" 2>&1 || rc=$?
  echo "$rc" >"$LOGS/$t.rc"
  echo $(( $(date +%s) - start )) >"$LOGS/$t.secs"
}

if [ "$REPORT" = 0 ]; then
  echo "== build (cargo +nightly fuzz build, release with debug assertions, AddressSanitizer)"
  CARGO_INCREMENTAL=0 nice -n "$BUILD_NICE" cargo +nightly fuzz build
  [ -d "$DATA" ] || echo "fuzz.sh: $DATA is absent; seeding from fuzz/seeds only"
  STARTED="$(date -u +%Y-%m-%dT%H:%M:%SZ)"
  START_S="$(date +%s)"
  echo "== fuzz ${#LIST[@]} targets, ${SECONDS_PER_TARGET} s each, $JOBS at a time (started $STARTED)"
  for t in "${LIST[@]}"; do
    [ -x "$BIN/$t" ] || { echo "fuzz.sh: no target '$t' (cargo +nightly fuzz list)" >&2; exit 2; }
    rm -f "$LOGS/$t.rc" "$LOGS/$t.secs"
  done
  for t in "${LIST[@]}"; do
    while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n || true; done
    run_one "$t" &
  done
  wait
  WALL=$(( $(date +%s) - START_S ))
fi

SUMMARY="$LOGS/summary.tsv"
printf 'target\tseconds\texecutions\tcov\tft\tcorpus\tcrashes\n' >"$SUMMARY"
FAILED=0
printf '%-20s %8s %12s %8s %8s %8s %8s\n' target seconds executions cov ft corpus crashes
for t in "${LIST[@]}"; do
  log="$LOGS/$t.log"
  if [ ! -f "$log" ]; then printf '%-20s no log in %s\n' "$t" "$LOGS"; FAILED=1; continue; fi
  rc="$(cat "$LOGS/$t.rc" 2>/dev/null || echo 1)"
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)"
  secs="$(cat "$LOGS/$t.secs" 2>/dev/null || echo '?')"
  stats="$(grep -E '^#[0-9]+' "$log" | grep ' cov: ' | tail -n 1 || true)"
  cov="$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$stats")"
  ft="$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$stats")"
  corp="$(sed -n 's/.* corp: \([0-9]*\)\/.*/\1/p' <<<"$stats")"
  crashes=0
  if [ "$rc" != 0 ]; then crashes=1; FAILED=1; fi
  printf '%-20s %8s %12s %8s %8s %8s %8s\n' "$t" "$secs" "${execs:-?}" "${cov:-?}" "${ft:-?}" "${corp:-?}" "$crashes"
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$t" "$secs" "${execs:-}" "${cov:-}" "${ft:-}" "${corp:-}" "$crashes" >>"$SUMMARY"
  if [ "$rc" != 0 ]; then
    echo "   $t crashed (exit $rc); the input: $(grep -o 'Test unit written to .*' "$log" | tail -n 1 | cut -d' ' -f5-)"
    grep -m 3 -E "panicked at|ERROR: libFuzzer|ERROR: AddressSanitizer|==[0-9]+== ERROR" "$log" | sed 's/^/     /' || true
  fi
done
[ "$REPORT" = 1 ] || echo "== $(nproc) CPUs, ${WALL} s wall-clock, started $STARTED; summary in $SUMMARY"
[ "$FAILED" = 0 ] || { echo "fuzz.sh: a target crashed (or left no log); reproduce with cargo +nightly fuzz run TARGET ARTIFACT" >&2; exit 1; }
