#!/usr/bin/env bash
# The project's test command: builds and packages the FMU, runs the Rust tests, then the Python
# (fmpy) and C-client tests in tests/python against fmu/HalfCar.fmu. Runnable from any cwd.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT="$(pwd)"

# (a) Python environment at .venv, reinstalled when tests/requirements.txt changes
VENV="$ROOT/.venv"
REQ="$ROOT/tests/requirements.txt"
STAMP="$VENV/.requirements.sha256"
if [ ! -x "$VENV/bin/python" ]; then
    echo "== creating $VENV"
    python3 -m venv "$VENV"
    rm -f "$STAMP"
fi
want="$(sha256sum "$REQ" | cut -d' ' -f1)"
have="$(cat "$STAMP" 2>/dev/null || true)"
if [ "$want" != "$have" ]; then
    echo "== pip install -r tests/requirements.txt"
    "$VENV/bin/python" -m pip install --disable-pip-version-check -q -r "$REQ"
    echo "$want" > "$STAMP"
fi

# (b) build and package the FMU (fmu/HalfCar.fmu, fmu/include/halfcar_fmi2.h)
echo "== cargo build --release"
cargo build --release

# (c) Rust tests
echo "== cargo test --release"
cargo test --release

# (d) Python and C-client tests against the packaged FMU
echo "== pytest tests/python"
"$VENV/bin/python" -m pytest -q tests/python
