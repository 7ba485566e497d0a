"""valgrind memcheck over the whole life of every packaged FMU (tests/c/lifecycle.c): Co-Simulation
with input and output derivatives, FMU states (taken, overwritten, serialized, de-serialized,
restored, one restored after a reset and left for fmi2FreeInstance), refused calls, and Model
Exchange where offered. Zero memcheck errors, zero bytes definitely or indirectly lost.

Needs valgrind (Debian: apt-get install valgrind); skipped with the reason without it."""

from __future__ import annotations

import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from support.fmi import REPO

SOURCE = REPO / "tests" / "c" / "lifecycle.c"
INCLUDE_DIR = REPO / "fmu" / "include"
FMUS = sorted((REPO / "fmu").glob("*.fmu"))
# Communication steps per kind: enough to reach the stepping's caches and the transition
# computations; the H-infinity syntheses dominate the run time under memcheck.
STEPS = 20


@pytest.fixture(scope="module")
def lifecycle(tmp_path_factory) -> Path:
    cc = shutil.which("cc")
    assert cc, "no C compiler (cc) on PATH"
    out = tmp_path_factory.mktemp("lifecycle") / "lifecycle"
    cmd = [cc, "-O1", "-g", "-Wall", "-Werror", "-I", str(INCLUDE_DIR), "-o", str(out), str(SOURCE), "-ldl"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(cmd)}\n{p.stdout}\n{p.stderr}"
    return out


def arguments(fmu: Path, unpack: Path) -> list[str]:
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(unpack)
    root = ET.parse(unpack / "modelDescription.xml").getroot()
    identifier = root.find("CoSimulation").get("modelIdentifier")
    real = [v for v in root.find("ModelVariables").iter("ScalarVariable") if v.find("Real") is not None]
    inputs = [v.get("valueReference") for v in real if v.get("causality") == "input"]
    outputs = [v.get("valueReference") for v in real if v.get("causality") == "output"]
    states = len(root.find("ModelStructure").find("Derivatives") or [])
    model_exchange = root.find("ModelExchange") is not None
    library = unpack / "binaries" / "linux64" / f"{identifier}.so"
    resources = (unpack / "resources").as_uri()
    return [str(library), root.get("guid"), resources, ",".join(inputs) or "-", ",".join(outputs),
            str(states), str(int(model_exchange)), str(STEPS)]


def memcheck_command(fmu: Path, lifecycle: Path, unpack: Path) -> list[str]:
    valgrind = shutil.which("valgrind")
    return [valgrind, "--tool=memcheck", "--leak-check=full", "--show-leak-kinds=definite,indirect",
            "--errors-for-leak-kinds=definite,indirect", "--error-exitcode=99",
            str(lifecycle), *arguments(fmu, unpack)]


@pytest.fixture(scope="module")
def reports(lifecycle, tmp_path_factory) -> dict:
    """Every FMU's memcheck run, two at a time (the machine's two cores: most of the time is the
    H-infinity syntheses under valgrind, one per FMU), the two slowest first: {stem: (exit, stdout,
    stderr)}."""
    if shutil.which("valgrind") is None:
        return {}
    root = tmp_path_factory.mktemp("memcheck")
    slow_first = sorted(FMUS, key=lambda f: "Hinf" not in f.stem)

    def run(fmu: Path):
        p = subprocess.run(memcheck_command(fmu, lifecycle, root / fmu.stem), capture_output=True, text=True,
                           timeout=900)
        return fmu.stem, (p.returncode, p.stdout, p.stderr)

    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(run, slow_first))


@pytest.mark.parametrize("fmu", FMUS, ids=[f.stem for f in FMUS])
def test_a_whole_lifecycle_leaks_nothing_and_touches_no_invalid_memory(fmu, reports):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind not found (Debian: apt-get install valgrind)")
    returncode, stdout, report = reports[fmu.stem]
    assert returncode == 0, f"exit {returncode}\n{stdout}\n{report[-6000:]}"
    assert re.search(r"ERROR SUMMARY: 0 errors", report), report[-3000:]
    for kind in ("definitely", "indirectly"):
        lost = re.search(rf"{kind} lost: ([\d,]+) bytes", report)
        # No leak summary at all: every block was freed.
        assert lost is None or lost.group(1) == "0", report[-3000:]
    assert "All heap blocks were freed" in report or "definitely lost: 0 bytes" in report, report[-3000:]
