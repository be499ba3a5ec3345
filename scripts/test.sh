#!/usr/bin/env bash
# Runs every check CI runs, the same way, on a fresh machine or a working copy: installs the
# Python package and its test dependencies into .venv (unless a virtual environment is active),
# then lints and tests the Rust core, the bindings and the Python package.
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
