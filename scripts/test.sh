#!/usr/bin/env bash
# Runs every check CI runs, the same way, on a fresh machine or a working copy: installs the
# Python package and all its test dependencies (SB3, RL Zoo, Ray/RLlib, torch) into .venv (unless
# a virtual environment is active), then lints and tests the Rust core, the bindings and the
# Python package; then runs the Python tests again in two light virtual environments for the two
# ends of the supported Gymnasium range: .venv-gym-newest (the newest 1.x pip resolves) and
# .venv-gym11 (1.1.1), neither with anything optional (pytest and hypothesis only).
#
# Disk: torch with its CUDA libraries is ~5 GB installed, so it is installed once, into .venv, and
# pip keeps no wheel cache (--no-cache-dir: the cache would hold another ~4 GB of wheels). An
# earlier layout with a second torch venv for Ray ran CI's machine out of disk.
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

pip_install() { "$1" -m pip install --quiet --no-cache-dir "${@:2}"; }
disk_free() { df -h . | awk 'NR == 2 { print "disk free here:", $4, "of", $2 }'; }
disk_free

step "install the package and its test dependencies"
pip_install python --upgrade pip
# Ray pins its own Gymnasium (ray[rllib] 2.60: 1.2.2), so this venv runs that one; the newest 1.x
# gets its own light venv below.
pip_install python ".[dev,ray]"
disk_free # the peak: torch and its CUDA wheels are in

step "rust: format and lints"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings

step "rust: tests of the core (no Python needed)"
cargo test --release --locked -p compush-core

step "python: format, lints and types"
ruff format --check envs tests benchmarks baselines
ruff check envs tests benchmarks baselines
mypy envs/compush

step "python: tests against the installed package (SB3, RL Zoo, Ray)"
# tests/test_ray.py and the SB3 tests skip where their imports fail; here they must not.
python -c 'import ray, ray.rllib, torch, stable_baselines3 as sb3
print("ray", ray.__version__, "torch", torch.__version__, "stable-baselines3", sb3.__version__)'
python -c 'import gymnasium; print(".venv runs gymnasium", gymnasium.__version__, "(as ray[rllib] pins it)")'
python -m pytest -q

# The two ends of the Gymnasium range. Each venv installs the package from this checkout (the
# Rust build is cargo's incremental one, already done above) and runs the whole Python suite:
# what needs a missing optional dependency (SB3, pygame, Ray) skips. The stubtest check needs
# mypy, which only .venv has; the stub does not depend on Gymnasium.
extra_venv() {
  local dir=$1
  shift
  if [ ! -x "$dir/bin/python" ]; then
    python3 -m venv "$dir"
    echo '*' >"$dir/.gitignore" # keep the venv out of git status (Python < 3.13 does not)
  fi
  pip_install "$dir/bin/python" --upgrade pip
  PYO3_PYTHON="$dir/bin/python" pip_install "$dir/bin/python" "$@"
}
no_stubtest=(--deselect tests/test_bindings.py::test_stub_matches_the_extension)

step "python: the newest Gymnasium (.venv-gym-newest: newest gymnasium 1.x, no optional dependencies)"
extra_venv .venv-gym-newest . --upgrade "gymnasium<2" pytest hypothesis
.venv-gym-newest/bin/python -c 'import gymnasium; print("gymnasium", gymnasium.__version__)'
.venv-gym-newest/bin/python -m pytest -q "${no_stubtest[@]}"

step "python: the oldest supported Gymnasium (.venv-gym11: gymnasium 1.1.1, no optional dependencies)"
extra_venv .venv-gym11 . "gymnasium==1.1.1" pytest hypothesis
.venv-gym11/bin/python -c 'import gymnasium, sys; print("gymnasium", gymnasium.__version__); sys.exit(gymnasium.__version__ != "1.1.1")'
.venv-gym11/bin/python -m pytest -q "${no_stubtest[@]}"
disk_free
