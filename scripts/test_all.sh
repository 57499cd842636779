#!/usr/bin/env bash
# Runs every test of bravo7 from a fresh checkout: the Rust workspace (cargo test), then the Python
# package built and installed into a virtual environment with its test dependencies (pytest,
# Pinocchio, mypy), then pytest. Installs everything it needs; needs only cargo and python3.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${BRAVO7_VENV:-.venv}

# The manufacturer's URDFs and documents are not in the repository: the tests that need them look in
# $BRAVO7_REFERENCE (default ../shared/reference) and pass without checking, saying so, when it is
# absent. BRAVO7_REQUIRE_REFERENCE=1 (set by CI) turns their absence into a failure.
reference=${BRAVO7_REFERENCE:-$(cd .. && pwd)/shared/reference}
if [ -d "$reference" ]; then
    echo "== reference material: $reference"
else
    echo "== reference material not found at $reference: the tests that compare with the manufacturer's"
    echo "   URDFs are skipped (set BRAVO7_REFERENCE to run them)"
fi

echo "== cargo test (bravo7-core and the bravo7 root package)"
cargo test --locked

echo "== Python package and test dependencies into $venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet ".[test]"

echo "== pytest"
"$venv/bin/python" -m pytest -q -rs
