#!/usr/bin/env bash
# Runs every check CI runs, the same way, on a fresh machine or a working copy: installs the
# Python package and all its test dependencies (SB3, RL Zoo, Ray/RLlib, torch) into this
# checkout's own .venv, then lints and tests the Rust core, the bindings and the Python package;
# then runs the Python tests again in two light virtual environments for the two ends of the
# supported Gymnasium range: .venv-gym-newest (the newest 1.x pip resolves) and .venv-gym11
# (1.1.1), neither with anything optional (pytest and hypothesis only).
#
# It never installs into the virtual environment active in your shell (it would put ~6.6 GB of
# torch, Ray and the rest there): it always uses .venv here, made when missing. To run in the
# active one instead, opt in with COMPUSH_TEST_ACTIVE_VENV=1.
#
# Disk: torch with its CUDA libraries is ~5 GB installed, so it is installed once, into .venv, and
# pip keeps no wheel cache (--no-cache-dir: the cache would hold another ~4 GB of wheels). An
# earlier layout with a second torch venv for Ray ran CI's machine out of disk.
set -euo pipefail
cd "$(dirname "$0")/.."

started=$SECONDS
step() { printf '\n== [%dm%02ds] %s\n' $(((SECONDS - started) / 60)) $(((SECONDS - started) % 60)) "$*"; }

cat <<'EOF_TIME'
scripts/test.sh: every check CI runs. On a 2-core machine the whole run takes about 25 minutes
(CI's takes ~23): the first install of torch, Ray and the rest into .venv ~5 min (later runs
reuse .venv and take seconds there), the Rust build and tests a few minutes, the Python suite
~5 min in each of the three venvs. Each step below prints when it started.
EOF_TIME

if [ -n "${VIRTUAL_ENV:-}" ] && [ "${COMPUSH_TEST_ACTIVE_VENV:-0}" = 1 ]; then
  echo "using the active virtual environment $VIRTUAL_ENV (COMPUSH_TEST_ACTIVE_VENV=1)"
else
  if [ -n "${VIRTUAL_ENV:-}" ]; then
    echo "not touching the active virtual environment $VIRTUAL_ENV: using $(pwd)/.venv" \
      "(COMPUSH_TEST_ACTIVE_VENV=1 uses the active one)"
    # The base interpreter makes .venv, not the active venv's (a script does not inherit the
    # shell's `deactivate`, so the venv's bin leaves PATH here).
    PATH=$(printf '%s' "$PATH" | tr ':' '\n' | grep -vxF "$VIRTUAL_ENV/bin" | paste -sd: -)
    unset VIRTUAL_ENV PYTHONHOME
  fi
  if [ ! -x .venv/bin/python ]; then
    step "create .venv"
    python3 -m venv .venv
  fi
  # shellcheck disable=SC1091
  . .venv/bin/activate
fi
export PYO3_PYTHON="$(command -v python)"

# pip prints a line per package it collects, downloads, builds and installs (the downloads of
# torch and its CUDA wheels are the long ones); --progress-bar off keeps a log readable.
pip_install() { "$1" -m pip install --no-cache-dir --progress-bar off --no-color "${@:2}"; }
pip_quiet() { "$1" -m pip install --quiet --no-cache-dir "${@:2}"; }
disk_free() { df -h . | awk 'NR == 2 { print "disk free here:", $4, "of", $2 }'; }
disk_free

step "install the package and its test dependencies into $(dirname "$(dirname "$PYO3_PYTHON")")"
echo "(first time: ~2.5 GB to download, ~5 min; the Rust extension builds as 'Building wheel for compush')"
pip_quiet python --upgrade pip
# Ray pins its own Gymnasium (ray[rllib] 2.60: 1.2.2), so this venv runs that one; the newest 1.x
# gets its own light venv below.
pip_install python ".[dev,ray]"
disk_free # the peak: torch and its CUDA wheels are in

step "rust: format and lints"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
# Broken intra-doc links (a unit written [m] reads as one) fail here, not silently in the docs.
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

step "rust: tests of the core (no Python needed)"
cargo test --release --locked -p compush-core

step "python: format, lints and types"
ruff format --check envs tests benchmarks baselines scripts
ruff check envs tests benchmarks baselines scripts
mypy  # the files pyproject.toml names: envs/compush and benchmarks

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
  pip_quiet "$dir/bin/python" --upgrade pip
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
step "done: every check passed"
