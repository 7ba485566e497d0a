"""The packaged shared object loads on old Linux: the highest GLIBC symbol version it needs is at most
2.17 (RHEL 7; build.rs links it with zig against glibc 2.17, build/packaging.rs), it is stripped, and it
exports the fmi2* functions only. Read from the ELF with readelf (binutils, which every gcc brings)."""

from __future__ import annotations

import re
import shutil
import subprocess
import zipfile

import pytest

from support.controllers import ALL_CONTROLLERS, BASELINE_CONTROLLERS
from support.fmi import REPO
from support.loops import PLANT, controllers

BASELINE = (2, 17)


def binary(tmp_path, name: str):
    with zipfile.ZipFile(REPO / "fmu" / f"{name}.fmu") as z:
        data = z.read(f"binaries/linux64/{name}.so")
    path = tmp_path / f"{name}.so"
    path.write_bytes(data)
    return path


def readelf(*args) -> str:
    tool = shutil.which("readelf")
    assert tool, "readelf (binutils) not on PATH"
    p = subprocess.run([tool, "-W", *args], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


@pytest.mark.parametrize("name", [PLANT] + controllers())
def test_the_binary_needs_at_most_glibc_2_17_is_stripped_and_exports_fmi2_only(tmp_path, name):
    so = binary(tmp_path, name)
    needed = {tuple(int(x) for x in v.split(".")) for v in re.findall(r"GLIBC_(\d+(?:\.\d+)+)", readelf("-V", str(so)))}
    assert needed, "no GLIBC version needed at all: not a glibc binary?"
    highest = max(needed)
    print(f"{name}.so needs GLIBC_{'.'.join(map(str, highest))} at most ({so.stat().st_size} bytes)")
    assert highest <= BASELINE, f"needs GLIBC_{'.'.join(map(str, highest))}: link with zig (pip install ziglang)"
    sections = readelf("-S", str(so))
    assert ".symtab" not in sections and ".debug_info" not in sections, "not stripped"
    defined = set()
    for line in readelf("--dyn-syms", str(so)).splitlines():
        fields = line.split()
        if len(fields) >= 8 and fields[6] != "UND" and fields[3] in ("FUNC", "OBJECT"):
            defined.add(fields[7].split("@")[0])
    assert defined and all(s.startswith("fmi2") for s in defined), sorted(s for s in defined if not s.startswith("fmi2"))
    assert len(defined) == 44


def test_a_rebuild_with_nothing_changed_rewrites_no_package():
    """`cargo build --release` (what `cargo test --release` runs first) with no source changed leaves
    fmu/, ssp/ and the C header alone: build.rs writes a file only when its bytes change, and cargo
    does not rerun it at all when nothing it depends on changed."""
    cargo = shutil.which("cargo")
    assert cargo, "cargo not on PATH"
    products = sorted((REPO / "fmu").glob("*.fmu")) + sorted((REPO / "ssp").glob("*.ssp"))
    products.append(REPO / "fmu" / "include" / "halfcar_fmi2.h")
    # HalfCar, Road and every controller's FMU; two closed-loop SSPs per controller (with the plant's
    # bump, and driven by Road.fmu); the header
    controllers = ALL_CONTROLLERS + BASELINE_CONTROLLERS
    assert len(products) == 2 + 3 * len(controllers) + 1
    before = {p: p.stat().st_mtime_ns for p in products}
    p = subprocess.run([cargo, "build", "--release", "--manifest-path", str(REPO / "Cargo.toml")],
                       capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stderr
    changed = [str(q.relative_to(REPO)) for q in products if q.stat().st_mtime_ns != before[q]]
    assert not changed, changed
