#!/usr/bin/env bash
# Runs every check and test of parse3d: unused dependencies, formatting, clippy, rustdoc with warnings as errors, all Rust tests (unit, integration,
# doc), then builds the release Python wheel (what `pip install ./python` builds), installs it into .venv and runs
# pytest against it (with the Ray and Dask extras installed, so the distributed tests run). This is what CI runs.
# With PARSE3D_FUZZ=1 it ends with a 20 s smoke run of every fuzz target (scripts/fuzz.sh; needs nightly and
# cargo-fuzz; CI does not set it).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export ORT_DYLIB_PATH="${ORT_DYLIB_PATH:-$(.venv/bin/python scripts/ort_lib.py)}"

echo "== unused dependencies (cargo machete)"
command -v cargo-machete >/dev/null 2>&1 || cargo install --locked --quiet cargo-machete --version "~0.9"  # 0.10 needs a newer rustc
cargo machete
echo "== cargo fmt"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
echo "== cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
echo "== cargo test"
cargo test --workspace --quiet
echo "== python wheel (release, as pip install ./python builds it)"
rm -rf target/wheels
(cd python && ../.venv/bin/maturin build --release --quiet -o ../target/wheels)
.venv/bin/python -m pip install -q --disable-pip-version-check --force-reinstall --no-deps target/wheels/parse3d-*.whl
echo "== extras for the distributed tests (parse3d[ray], parse3d[dask])"
if ! .venv/bin/python -c "import ray, dask, distributed, pandas, pyarrow" >/dev/null 2>&1; then
  .venv/bin/python -m pip install -q --disable-pip-version-check "ray[data]>=2.9" "dask>=2023.1" \
    "distributed>=2023.1" "pandas>=1.5" "pyarrow>=12"
fi
echo "== pytest"
(cd python/tests && ../../.venv/bin/python -m pytest -q)
if [ "${PARSE3D_FUZZ:-}" = 1 ]; then
  echo "== fuzz smoke run (PARSE3D_FUZZ=1; 20 s per target)"
  scripts/fuzz.sh 20
fi
