"""A real C client (tests/c/client.c) against the cbindgen header and the packaged .so."""

from __future__ import annotations

import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from support.fmi import REPO, read_reference

CLIENT_SRC = REPO / "tests" / "c" / "client.c"
INCLUDE_DIR = REPO / "fmu" / "include"
HEADER = INCLUDE_DIR / "halfcar_fmi2.h"


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    assert HEADER.is_file(), f"{HEADER} missing"
    cc = shutil.which("cc")
    assert cc, "no C compiler (cc) on PATH"
    out = tmp_path_factory.mktemp("c_client") / "client"
    cmd = [cc, "-Wall", "-Werror", "-I", str(INCLUDE_DIR), "-o", str(out), str(CLIENT_SRC), "-ldl"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(cmd)}\n{p.stdout}\n{p.stderr}"
    return out


@pytest.fixture(scope="module")
def so_and_guid(fmu_path, tmp_path_factory):
    d = tmp_path_factory.mktemp("c_client_so")
    with zipfile.ZipFile(fmu_path) as zf:
        zf.extract("binaries/linux64/HalfCar.so", d)
        root = ET.fromstring(zf.read("modelDescription.xml"))
    guid = root.get("guid")
    assert guid
    vrs = [int(v.get("valueReference")) for v in root.iter("ScalarVariable") if v.get("name") == "x_b"]
    assert vrs == [28], f"client.c hard-codes VR_X_B = 28, modelDescription says {vrs}"
    return d / "binaries" / "linux64" / "HalfCar.so", guid


def _run(client, so, guid):
    p = subprocess.run([str(client), str(so), guid], capture_output=True, text=True, timeout=60)
    return p, p.stdout + p.stderr


def test_c_client_runs_and_matches_reference_peak(client, so_and_guid):
    so, guid = so_and_guid
    p, out = _run(client, so, guid)
    print(out[-3000:])
    assert p.returncode == 0, out
    m_x = re.search(r"^x_b (\S+)$", p.stdout, re.M)
    m_peak = re.search(r"^peak_abs_x_b (\S+)$", p.stdout, re.M)
    assert m_x and m_peak, p.stdout
    x_b, peak = float(m_x.group(1)), float(m_peak.group(1))

    ref = read_reference("open_loop_bump.csv")
    upto = ref["time"] <= 3.1 + 1e-9
    ref_peak = float(np.max(np.abs(ref["x_b"][upto])))
    ref_x = float(np.interp(3.1, ref["time"], ref["x_b"]))
    print(f"C client: x_b(3.1) = {x_b!r} (reference {ref_x!r}), peak |x_b| = {peak!r} "
          f"(reference {ref_peak!r}), peak error {abs(peak - ref_peak) / ref_peak:.4%}")
    assert ref_peak > 1e-3
    assert abs(peak - ref_peak) <= 0.005 * ref_peak
    assert abs(x_b - ref_x) <= 0.005 * float(np.max(np.abs(ref["x_b"])))


def test_c_client_with_wrong_guid_fails_cleanly(client, so_and_guid):
    so, _ = so_and_guid
    p, out = _run(client, so, "{00000000-0000-0000-0000-000000000000}")
    assert p.returncode == 1, out   # instantiate returned NULL, no crash
    assert "guid" in p.stdout.lower(), out   # the FMU's log went through the variadic C logger
