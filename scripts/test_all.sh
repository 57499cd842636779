#!/usr/bin/env bash
# Runs every test of bravo7 from a fresh checkout: the Rust workspace (cargo test), then the Python
# package built and installed into a virtual environment with its test dependencies (pytest,
# Pinocchio, mypy), then pytest. Installs everything it needs; needs only cargo and python3.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${BRAVO7_VENV:-.venv}

echo "== cargo test (bravo7-core and the bravo7 root package)"
cargo test --locked

echo "== Python package and test dependencies into $venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet ".[test]"

echo "== pytest"
"$venv/bin/python" -m pytest -q
