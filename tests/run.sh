#!/usr/bin/env bash
# The project's test command: builds and packages the FMU, runs the Rust tests, then the Python
# (fmpy) and C-client tests in tests/python against fmu/HalfCar.fmu. Runnable from any cwd.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT="$(pwd)"

# (0) prerequisites: one line naming what to install, before anything is built or installed
missing() { echo "tests/run.sh: $1" >&2; exit 1; }
command -v cargo >/dev/null 2>&1 \
    || missing "cargo is not on PATH: install a Rust toolchain (https://rustup.rs, or Debian: apt-get install cargo)"
command -v python3 >/dev/null 2>&1 \
    || missing "python3 is not on PATH: install Python 3.11 (Debian: apt-get install python3 python3-venv)"
if [ ! -x "$ROOT/.venv/bin/python" ]; then
    probe="$(mktemp -d)"
    if ! python3 -m venv "$probe/venv" >/dev/null 2>&1 || ! "$probe/venv/bin/python" -m ensurepip --version >/dev/null 2>&1; then
        rm -rf "$probe"
        missing "python3 -m venv is not available: install python3-venv (Debian: apt-get install python3-venv)"
    fi
    rm -rf "$probe"
fi
command -v cc >/dev/null 2>&1 \
    || missing "no C compiler cc on PATH (Rust links with it, the C-client test compiles with it): install gcc or clang (Debian: apt-get install gcc)"
command -v chromium >/dev/null 2>&1 \
    || missing "chromium is not on PATH (tests/python/test_report.py renders the main job's HTML report in it, headless): install it (Debian: apt-get install chromium)"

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

# (b) build and package the FMUs (fmu/*.fmu, fmu/include/halfcar_fmi2.h, ssp/*.ssp); build.rs links the
# binaries with the zig of .venv (ziglang, from tests/requirements.txt) against glibc 2.17
echo "== cargo build --release"
cargo build --release

# (c) Rust tests
echo "== cargo test --release"
cargo test --release

# (d) the code as it is committed: formatted (rustfmt.toml) and lint-free; clippy checks in the
# release profile, whose dependencies (c) has already built
echo "== cargo fmt --check, cargo clippy"
cargo fmt --all --check
cargo clippy --release --all-targets -- -D warnings

# (e) Python and C-client tests against the packaged FMU, in two pytest processes, one per core of the
# machine the suite is sized for (the tests are single-threaded): three long files in one, every other
# file in the other. The convergence scans marked `slow` (docs/TESTING.md) run only with HALFCAR_SLOW=1.
echo "== pytest tests/python"
select=(-m "not slow")
if [ "${HALFCAR_SLOW:-0}" = 1 ]; then select=(); fi
long=(tests/python/test_default_steps.py tests/python/test_memcheck.py tests/python/test_ssp.py)
logs="$(mktemp -d)"
"$VENV/bin/python" -m pytest -q "${select[@]}" "${long[@]}" >"$logs/long.log" 2>&1 &
long_pid=$!
rest=0
"$VENV/bin/python" -m pytest -q "${select[@]}" "${long[@]/#/--ignore=}" tests/python || rest=$?
status=0
wait "$long_pid" || status=$?
echo "== pytest ${long[*]}"
cat "$logs/long.log"
rm -rf "$logs"
[ "$rest" -eq 0 ] && [ "$status" -eq 0 ]
