#!/usr/bin/env bash
# Runs every check CI runs, the same way, on a fresh machine or a working copy: installs the
# Python package and its test dependencies into .venv (unless a virtual environment is active),
# then lints and tests the Rust core, the bindings and the Python package; then runs the Python
# tests again in two more virtual environments, for the two ends of the supported Gymnasium range
# and the Ray path: .venv-ray (compush[ray]: Ray/RLlib, which pins Gymnasium 1.2.x, and torch)
# and .venv-gym11 (the oldest supported Gymnasium, 1.1.1, and nothing optional).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n== %s\n' "$*"; }

if [ -z "${VIRTUAL_ENV:-}" ]; then
  if [ ! -x .venv/bin/python ]; then
    step "create .venv"
    python3 -m venv .venv
  fi
  # shellcheck disable=SC1091
  . .venv/bin/activate
fi
export PYO3_PYTHON="$(command -v python)"

step "install the package and its test dependencies"
python -m pip install --quiet --upgrade pip
python -m pip install --quiet ".[dev]"

step "rust: format and lints"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings

step "rust: tests of the core (no Python needed)"
cargo test --release --locked -p compush-core

step "python: format, lints and types"
ruff format --check envs tests benchmarks baselines
ruff check envs tests benchmarks baselines
mypy envs/compush

step "python: tests against the installed package"
python -m pytest -q

# The other ends of the Gymnasium range, and Ray. Each venv installs the package from this
# checkout (the Rust build is cargo's incremental one, already done above) and runs the whole
# Python suite: what needs a missing optional dependency (SB3, pygame, Ray) skips. The stubtest
# check needs mypy, which only .venv has; the stub does not depend on Gymnasium or Ray.
extra_venv() {
  local dir=$1
  shift
  if [ ! -x "$dir/bin/python" ]; then
    python3 -m venv "$dir"
    echo '*' >"$dir/.gitignore" # keep the venv out of git status (Python < 3.13 does not)
  fi
  "$dir/bin/python" -m pip install --quiet --upgrade pip
  PYO3_PYTHON="$dir/bin/python" "$dir/bin/python" -m pip install --quiet "$@"
  "$dir/bin/python" -c 'import gymnasium; print("gymnasium", gymnasium.__version__)'
}
no_stubtest=(--deselect tests/test_bindings.py::test_stub_matches_the_extension)

python -c 'import gymnasium; print(".venv (above) ran gymnasium", gymnasium.__version__, "(the newest 1.x pip resolves)")'

step "python: Ray and RLlib (.venv-ray: compush[ray], Gymnasium as ray[rllib] pins it)"
extra_venv .venv-ray ".[ray]" pytest
# tests/test_ray.py skips where `import ray` fails; here it must not: fail loudly instead.
.venv-ray/bin/python -c 'import ray, ray.rllib, torch; print("ray", ray.__version__, "torch", torch.__version__)'
.venv-ray/bin/python -m pytest -q "${no_stubtest[@]}"

step "python: the oldest supported Gymnasium (.venv-gym11: gymnasium 1.1.1, no optional dependencies)"
extra_venv .venv-gym11 . "gymnasium==1.1.1" pytest
.venv-gym11/bin/python -c 'import gymnasium, sys; sys.exit(gymnasium.__version__ != "1.1.1")'
.venv-gym11/bin/python -m pytest -q "${no_stubtest[@]}"
