"""pytest fixtures of the HalfCar FMU tests: the packaged fmu/HalfCar.fmu, unzipped once per session,
and its model description. The helpers the tests share are in the package `support` (support/fmi.py
drives instances and records their log; support/cosim.py is the co-simulation master)."""

from __future__ import annotations

from pathlib import Path

import fmpy
import pytest
from fmpy import read_model_description

from support.fmi import FMU_PATH


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "slow: a convergence scan of minutes (a million communication steps or more); tests/run.sh deselects it "
        "unless HALFCAR_SLOW=1 (docs/TESTING.md lists each one and the faster test that covers it)")


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    assert FMU_PATH.is_file(), f"{FMU_PATH} missing: run `cargo build --release` first"
    return FMU_PATH


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory) -> str:
    return str(fmpy.extract(str(fmu_path), tmp_path_factory.mktemp("HalfCar_fmu")))


@pytest.fixture(scope="session")
def md(unzipdir):
    return read_model_description(unzipdir)


@pytest.fixture(scope="session")
def vr(md) -> dict[str, int]:
    return {v.name: v.valueReference for v in md.modelVariables}


@pytest.fixture(scope="session")
def log_categories(md) -> set[str]:
    return {c.name for c in md.logCategories}
