"""The main job: the `halfcar` binary that `cargo build --release` makes."""

from __future__ import annotations

import subprocess

from .fmi import REPO

BINARY = REPO / "target" / "release" / "halfcar"


def run_binary(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """`halfcar ARGS` from the repository root; its exit status must be 0 if `check`."""
    assert BINARY.is_file(), f"{BINARY} missing: run `cargo build --release` first"
    result = subprocess.run([str(BINARY), *args], cwd=REPO, capture_output=True, text=True, timeout=600)
    if check:
        assert result.returncode == 0, result.stderr
    return result
