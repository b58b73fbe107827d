#!/usr/bin/env bash
# The Python package's CI: builds the wheel into a fresh virtual environment and runs the
# Python tests against it (and against the `sim` CLI of the same checkout).
#
#   python/ci.sh [PYTHON]        # PYTHON: the interpreter (default: $PYTHON, else python3)
#
# Works on a clean checkout. With the warm target directory of `.ci/run` it builds only
# the extension crate (pyo3, numpy, the bindings: ~1-3 minutes on 2 cores) and the tests
# take ~15 s; from nothing, cargo builds the library's dependencies first (~20 minutes).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
python=${1:-${PYTHON:-python3}}

# The target directory `.ci/run` uses (reused when it exists), so the library and its
# dependencies are not built again.
cache=/var/cache/grasplab-target
if [ -z "${CARGO_TARGET_DIR:-}" ] && { [ -d "$cache" ] || mkdir -p "$cache" 2>/dev/null; }; then
  export CARGO_TARGET_DIR="$cache"
fi
target=${CARGO_TARGET_DIR:-$repo/target}
echo "python/ci.sh: $("$python" --version 2>&1) ($(command -v "$python")); target dir: $target"

# The tests compare the bindings with the CLI of the same sources: build it (a no-op
# after `cargo test --release`).
cargo build --release --bin sim --quiet

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
"$python" -m venv "$scratch/venv"
venv_python="$scratch/venv/bin/python"
export PIP_DISABLE_PIP_VERSION_CHECK=1
# One `pip install` from the checkout: maturin (the PEP 517 backend, fetched into pip's
# isolated build environment) builds the abi3 wheel with cargo.
start=$(date +%s)
# Ray is the optional dependency the sweep tests need (grasplab itself does not).
"$venv_python" -m pip install --quiet "$repo/python" pytest numpy "ray>=2.40"
echo "python/ci.sh: wheel built and installed in $(( $(date +%s) - start )) s"

# Bytecode and pytest's cache would land in the checkout.
export PYTHONDONTWRITEBYTECODE=1
GRASPLAB_SIM="$target/release/sim" GRASPLAB_REQUIRE_SIM=1 GRASPLAB_REQUIRE_RAY=1 \
  "$venv_python" -m pytest python/tests -q -p no:cacheprovider
